// Moving actors: their scripted paths against the closed forms (constant speed along the
// centreline, a triangle wave for the marshal's walk) and their mocap bodies in the World.
#include "limo/sim/world/actors.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <mujoco/mujoco.h>

#include "limo/sim/world/track_layouts.hpp"
#include "limo/sim/world/world.hpp"

namespace limo::sim::world {
namespace {

TEST(ActorPathsTest, CarDrivesTheCentrelineAtItsSpeedAndOffset) {
  const Track track = make_acceleration();  // a straight centreline along +x
  ActorSpec car;
  car.kind = ActorKind::kCar;
  car.s = 10.0;
  car.lateral = 1.5;
  car.speed = 12.0;
  car.start_time = 2.0;
  const ActorPaths paths({car}, track, nullptr);
  const Eigen::Vector2d start = track.centreline().point_at(10.0);
  for (const double t : {0.0, 1.9, 2.0, 3.0, 4.5}) {
    const Eigen::Isometry3d T = paths.pose(0, t);
    const double moved = 12.0 * std::max(0.0, t - 2.0);
    EXPECT_NEAR(T.translation().x(), start.x() + moved, 1e-6) << t;
    EXPECT_NEAR(T.translation().y(), start.y() + 1.5, 1e-6) << t;  // left of +x is +y
    EXPECT_NEAR(T.translation().z(), 0.0, 1e-12);
    EXPECT_NEAR(T.linear()(0, 0), 1.0, 1e-9) << "heading along +x";
  }
}

TEST(ActorPathsTest, MarshalWalksBackAndForthOverItsSpan) {
  const Track track = make_acceleration();
  ActorSpec m;
  m.kind = ActorKind::kMarshal;
  m.s = 20.0;
  m.lateral = -4.0;
  m.speed = 1.4;
  m.span = 3.5;
  const ActorPaths paths({m}, track, nullptr);
  const Eigen::Vector2d base = track.centreline().point_at(20.0) + Eigen::Vector2d(0, -4.0);
  const double period = 2.0 * 3.5 / 1.4;  // out and back: 5 s
  for (double t = 0.0; t < 12.0; t += 0.37) {
    const double phase = std::fmod(t, period) / period;  // 0..1
    const double along = 3.5 * (phase <= 0.5 ? 2.0 * phase : 2.0 - 2.0 * phase);
    const Eigen::Isometry3d T = paths.pose(0, t);
    EXPECT_NEAR(T.translation().x(), base.x() + along, 1e-6) << t;
    EXPECT_NEAR(T.translation().y(), base.y(), 1e-6) << t;
    EXPECT_NEAR(T.linear()(0, 0), phase <= 0.5 ? 1.0 : -1.0, 1e-9) << "faces where it walks";
  }
}

TEST(ActorPathsTest, BadSpecsAreRejectedWithTheField) {
  const Track track = make_acceleration();
  ActorSpec m;
  m.kind = ActorKind::kMarshal;
  m.span = 0.0;
  try {
    ActorPaths paths({m}, track, nullptr);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("span"), std::string::npos) << e.what();
  }
  ActorSpec c;
  c.speed = -1.0;
  EXPECT_THROW(ActorPaths({c}, track, nullptr), std::invalid_argument);
}

TEST(ActorPathsTest, WorldMovesTheMocapBodiesAlongThePaths) {
  WorldOptions opt;
  ActorSpec car;
  car.s = 5.0;
  car.lateral = 2.0;
  car.speed = 10.0;
  ActorSpec m;
  m.kind = ActorKind::kMarshal;
  m.s = 30.0;
  m.lateral = 3.0;
  m.speed = 1.4;
  opt.scene.actors = {car, m};
  World world(make_acceleration(), opt);
  const mjModel* model = world.model();
  ASSERT_EQ(model->nmocap, 2);
  for (int i = 0; i < 250; ++i) world.step();
  for (std::size_t a = 0; a < 2; ++a) {
    const int body = mj_name2id(model, mjOBJ_BODY, actor_body_name(opt.scene.actors[a], a).c_str());
    ASSERT_GE(body, 0);
    const int k = model->body_mocapid[body];
    const Eigen::Isometry3d T = world.actors().pose(a, world.time());
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(world.data()->mocap_pos[3 * k + j], T.translation()[j], 1e-9);
    // No contact, no dynamics: every actor geom is in group 3 with contype = conaffinity = 0.
    for (int g = model->body_geomadr[body];
         g < model->body_geomadr[body] + model->body_geomnum[body]; ++g) {
      EXPECT_EQ(model->geom_group[g], kGroupActors);
      EXPECT_EQ(model->geom_contype[g], 0);
      EXPECT_EQ(model->geom_conaffinity[g], 0);
    }
  }
  EXPECT_NEAR(world.actors().pose(0, world.time()).translation().x() -
                  world.actors().pose(0, 0.0).translation().x(),
              10.0 * world.time(), 1e-6);
}

}  // namespace
}  // namespace limo::sim::world
