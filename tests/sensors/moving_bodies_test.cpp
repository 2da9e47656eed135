// MovingBodies against sphere tracing of the primitives' signed distance functions (an
// independent, iterative reference), with the bodies moving between the interval's ends.
#include "limo/sim/sensors/moving_bodies.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../common/mujoco_test.hpp"
#include "limo/sim/world/track_layouts.hpp"
#include "limo/sim/world/world.hpp"

namespace limo::sim::sensors {
namespace {

using test::load_mjcf;

// One mocap body at the origin with the four primitive types, turned and offset in it.
constexpr const char* kModel = R"(
<mujoco>
  <worldbody>
    <geom name="ground" type="plane" size="10 10 0.1"/>
    <body name="actor" mocap="true" pos="0 0 0">
      <geom name="a_box_paint" type="box" size="0.6 0.3 0.2" pos="0.2 0 0.5" euler="0 0 20"/>
      <geom name="a_wheel_black" type="cylinder" size="0.25 0.1" pos="-0.6 0.4 0.25" euler="90 0 0"/>
      <geom name="a_trunk_vest" type="capsule" size="0.15 0.4" pos="0.9 -0.2 0.8" euler="0 30 0"/>
      <geom name="a_head_skin" type="sphere" size="0.12" pos="0 -0.5 1.1"/>
    </body>
  </worldbody>
</mujoco>)";

struct Prim {
  int type;  // 0 box, 1 cylinder, 2 capsule, 3 sphere
  Eigen::Vector3d size;
  Eigen::Isometry3d T;  // geom in body
};

Eigen::Isometry3d euler_pose(const Eigen::Vector3d& pos, const Eigen::Vector3d& euler_deg) {
  // MJCF's default eulerseq "xyz" (intrinsic x, then y, then z).
  const Eigen::Vector3d e = euler_deg * M_PI / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(e.x(), Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(e.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(e.z(), Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  T.translation() = pos;
  return T;
}

double sdf(const Prim& p, const Eigen::Vector3d& x_body) {
  const Eigen::Vector3d x = p.T.inverse() * x_body;
  switch (p.type) {
    case 0: {
      const Eigen::Vector3d q = x.cwiseAbs() - p.size;
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case 1: {
      const double dr = std::hypot(x.x(), x.y()) - p.size.x(), dz = std::abs(x.z()) - p.size.y();
      return std::min(std::max(dr, dz), 0.0) + std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
    }
    case 2: {
      const double z = std::clamp(x.z(), -p.size.y(), p.size.y());
      return (x - Eigen::Vector3d(0, 0, z)).norm() - p.size.x();
    }
    default:
      return x.norm() - p.size.x();
  }
}

// First surface along the ray by sphere tracing (the body posed at T_world_body).
double trace(const std::vector<Prim>& prims, const Eigen::Isometry3d& T_world_body,
             const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range) {
  const Eigen::Isometry3d T_bw = T_world_body.inverse();
  double s = 0.0;
  for (int i = 0; i < 100000 && s <= max_range; ++i) {
    const Eigen::Vector3d x = T_bw * (o + s * d);
    double dist = 1e9;
    for (const Prim& p : prims) dist = std::min(dist, sdf(p, x));
    if (dist < 1e-9) return s;
    s += dist;
  }
  return std::numeric_limits<double>::infinity();
}

TEST(MovingBodiesTest, RangesMatchSphereTracingOfTheMovingBody) {
  const auto model = load_mjcf(kModel);
  MovingBodies bodies(model.get());
  ASSERT_EQ(bodies.bodies(), 1u);
  ASSERT_EQ(bodies.surfaces().size(), 4u);
  EXPECT_FLOAT_EQ(bodies.surfaces()[0].reflectivity, 0.3f);   // paint
  EXPECT_FLOAT_EQ(bodies.surfaces()[1].reflectivity, 0.05f);  // black
  const std::vector<Prim> prims = {{0, {0.6, 0.3, 0.2}, euler_pose({0.2, 0, 0.5}, {0, 0, 20})},
                                   {1, {0.25, 0.1, 0}, euler_pose({-0.6, 0.4, 0.25}, {90, 0, 0})},
                                   {2, {0.15, 0.4, 0}, euler_pose({0.9, -0.2, 0.8}, {0, 30, 0})},
                                   {3, {0.12, 0, 0}, euler_pose({0, -0.5, 1.1}, {0, 0, 0})}};
  // The body drives 0.2 m and turns 0.1 rad over the interval (20 m/s, 10 rad/s for 10 ms).
  Eigen::Isometry3d T_a = Eigen::Isometry3d::Identity(), T_b = Eigen::Isometry3d::Identity();
  T_a.translation() << 5, 1, 0;
  T_b.translation() << 5.2, 1, 0;
  T_b.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::vector<Eigen::Isometry3d> at_a{T_a}, at_b{T_b};
  bodies.set_motion(at_a, 1.0, at_b, 1.01);

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), time(1.0, 1.01);
  int hits = 0, misses = 0;
  for (int k = 0; k < 4000; ++k) {
    const double t = time(rng);
    const double a = std::clamp((t - 1.0) / 0.01, 0.0, 1.0);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.1 * a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() << 5.0 + 0.2 * a, 1, 0;
    const Eigen::Vector3d o(0.5 * u(rng), 0.5 * u(rng), 1.0 + 0.5 * u(rng));
    const Eigen::Vector3d target =
        T * Eigen::Vector3d(1.2 * u(rng), 0.9 * u(rng), 0.7 + 0.6 * u(rng));
    const Eigen::Vector3d d = (target - o).normalized();
    const double expected = trace(prims, T, o, d, 30.0);
    const std::optional<MovingBodies::Hit> hit = bodies.intersect(o, d, t, 30.0);
    if (std::isinf(expected)) {
      EXPECT_FALSE(hit.has_value()) << "ray " << k;
      ++misses;
      continue;
    }
    ASSERT_TRUE(hit.has_value()) << "ray " << k << " expected range " << expected;
    EXPECT_NEAR(hit->range, expected, 1e-6) << "ray " << k;
    EXPECT_LT(hit->normal.dot(d), 0.0) << "the normal faces the ray";
    EXPECT_NEAR(hit->normal.norm(), 1.0, 1e-9);
    ++hits;
    // Shortened below the hit, the ray meets nothing.
    EXPECT_FALSE(bodies.intersect(o, d, t, expected - 1e-3).has_value());
  }
  EXPECT_GT(hits, 1000);
  EXPECT_GT(misses, 100);
}

TEST(MovingBodiesTest, RejectsWrongPoseCountsAndUnsupportedGeoms) {
  const auto model = load_mjcf(kModel);
  MovingBodies bodies(model.get());
  const std::vector<Eigen::Isometry3d> none, one{Eigen::Isometry3d::Identity()};
  EXPECT_THROW(bodies.set_motion(none, 0.0, none, 1.0), std::invalid_argument);
  EXPECT_THROW(bodies.set_motion(one, 1.0, one, 0.0), std::invalid_argument);
  const auto ellipsoid = load_mjcf(R"(<mujoco><worldbody><body name="e" mocap="true">
      <geom name="blob" type="ellipsoid" size="0.1 0.2 0.3"/></body></worldbody></mujoco>)");
  try {
    MovingBodies bad(ellipsoid.get());
    FAIL() << "an ellipsoid was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("blob"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace limo::sim::sensors

namespace limo::sim::sensors {
namespace {

// The World's actors as MovingBodies: a ray at each actor's chest hits it where its path says,
// and the static Embree scene leaves the actors out.
TEST(MovingBodiesTest, SeesTheWorldsActorsAtTheirScriptedPoses) {
  world::WorldOptions opt;
  world::ActorSpec car;
  car.s = 15.0;
  car.lateral = 2.0;
  car.speed = 10.0;
  world::ActorSpec marshal;
  marshal.kind = world::ActorKind::kMarshal;
  marshal.s = 30.0;
  marshal.lateral = 3.0;
  marshal.speed = 1.4;
  opt.scene.actors = {car, marshal};
  world::World w(world::make_acceleration(), opt);
  MovingBodies bodies(w.model());
  ASSERT_EQ(bodies.bodies(), 2u);
  EmbreeSceneConfig config;
  config.include_visual_only = true;
  const EmbreeScene fixed(w.model(), config);
  for (const double t : {0.0, 0.5, 1.0}) {
    std::vector<Eigen::Isometry3d> poses;
    for (std::size_t i = 0; i < 2; ++i) poses.push_back(w.actors().pose(i, t));
    bodies.set_motion(poses, t, poses, t + 0.001);
    for (std::size_t i = 0; i < 2; ++i) {
      // From 6 m to the actor's right, level with a point 0.5 m (car) / 1.2 m (marshal) up.
      const double z = i == 0 ? 0.45 : 1.2;
      const Eigen::Vector3d target = poses[i] * Eigen::Vector3d(0, 0, z);
      const Eigen::Vector3d o = target + poses[i].linear() * Eigen::Vector3d(0, -6.0, 0);
      const Eigen::Vector3d d = (target - o).normalized();
      const std::optional<MovingBodies::Hit> hit = bodies.intersect(o, d, t, 50.0);
      ASSERT_TRUE(hit.has_value()) << "actor " << i << " at t = " << t;
      // The car's side pods are 0.62 m from its axis; the marshal's capsule 0.18 m.
      EXPECT_NEAR(hit->range, i == 0 ? 6.0 - 0.62 : 6.0 - 0.18, 1e-6) << "actor " << i;
      const RayHit behind = fixed.intersect(o, d, 6.0);
      ASSERT_EQ(bodies.surfaces()[hit->surface].name.rfind("actor_", 0), 0u);
      EXPECT_FALSE(behind.hit && fixed.surfaces()[behind.geom].name.rfind("actor", 0) == 0)
          << "the static scene has no actor: " << fixed.surfaces()[behind.geom].name;
    }
  }
}

}  // namespace
}  // namespace limo::sim::sensors
