// The generated MJCF: compiles without warnings, follows the geometry contract for the
// LiDAR scene, cone meshes have the official sizes; the World's ground truth is
// consistent with closed-form statics and finite differences.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "../common/mujoco_test.hpp"
#include "limo/sim/world/mujoco_util.hpp"
#include "limo/sim/world/scene.hpp"
#include "limo/sim/world/track_io.hpp"
#include "limo/sim/world/track_layouts.hpp"
#include "limo/sim/world/world.hpp"

namespace limo::sim::world {
namespace {

using MujocoTest = test::MujocoTest;  // a MuJoCo warning fails the test

Track fsg() {
  return load_track(std::string(LIMO_SOURCE_DIR) + "/scenes/tracks/fssim_FSG.yaml");
}

using SceneContract = MujocoTest;

TEST_F(SceneContract, StaticGeometryIsWorldBodyGeomsAndCarIsGroup2) {
  WorldOptions opt;
  opt.scene.surroundings.enabled = true;
  opt.scene.ground.patches.push_back(FrictionPatch::rectangle({10, -5}, {30, 5}, 0.2));
  World world(fsg(), opt);
  const mjModel* m = world.model();
  int cones = 0, barriers = 0, decals = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    const std::string n = name ? name : "";
    if (m->geom_bodyid[g] == 0) {
      const int type = m->geom_type[g];
      EXPECT_TRUE(type == mjGEOM_PLANE || type == mjGEOM_BOX || type == mjGEOM_CYLINDER ||
                  type == mjGEOM_MESH)
          << n;
      EXPECT_TRUE(m->geom_group[g] == kGroupGround || m->geom_group[g] == kGroupCones) << n;
      cones += n.rfind("cone_", 0) == 0;
      barriers += n.rfind("barrier_", 0) == 0;
      decals += n.rfind("patch_", 0) == 0;
    } else {
      EXPECT_EQ(m->geom_group[g], kGroupCar) << n;
    }
  }
  EXPECT_EQ(cones, int(world.track().cones.size()));
  EXPECT_GT(barriers, 10);
  EXPECT_EQ(decals, 1);
  // Cone type recoverable from the lookup table and the name.
  for (std::size_t i = 0; i < world.cone_geoms().size(); ++i) {
    const auto& cg = world.cone_geoms()[i];
    EXPECT_EQ(cg.type, world.track().cones[i].type);
    const std::string n = mj_id2name(m, mjOBJ_GEOM, cg.geom_id);
    EXPECT_EQ(n, std::string("cone_") + cone_type_name(cg.type) + "_" + std::to_string(i));
    EXPECT_EQ(m->geom_type[cg.geom_id], mjGEOM_MESH);
  }
}

TEST_F(SceneContract, ConeMeshesHaveOfficialSizes) {
  Track t;
  t.name = "two_cones";
  t.closed = false;
  t.cones = {{{3.0, 4.0}, ConeType::kBlue}, {{-2.0, 1.0}, ConeType::kBigOrange}};
  t.start = {{-20, 0}, 0};
  t.build({{-10, 1.5}, {10, 1.5}}, {{-10, -1.5}, {10, -1.5}});
  World world(t);
  const mjModel* m = world.model();
  const mjData* d = world.data();
  const struct { double base, height; } want[2] = {{0.228, 0.325}, {0.285, 0.505}};
  for (int i = 0; i < 2; ++i) {
    const int g = world.cone_geoms()[i].geom_id;
    const int mesh = m->geom_dataid[g];
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R(d->geom_xmat + 9 * g);
    const Eigen::Vector3d p(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
    for (int v = 0; v < m->mesh_vertnum[mesh]; ++v) {
      const float* q = m->mesh_vert + 3 * (m->mesh_vertadr[mesh] + v);
      const Eigen::Vector3d w = p + R * Eigen::Vector3d(q[0], q[1], q[2]);
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
    EXPECT_NEAR(hi.x() - lo.x(), want[i].base, 1e-4);
    EXPECT_NEAR(hi.y() - lo.y(), want[i].base, 1e-4);
    EXPECT_NEAR(lo.z(), 0.0, 1e-5);
    EXPECT_NEAR(hi.z(), want[i].height, 1e-5);
    EXPECT_NEAR((lo + hi).x() / 2, t.cones[i].xy.x(), 1e-5);
    EXPECT_NEAR((lo + hi).y() / 2, t.cones[i].xy.y(), 1e-5);
  }
}

TEST_F(SceneContract, CarFootprintIsTheCompiledCarSeenFromAbove) {
  // car_footprint (what cone hits are counted with) against the geoms MuJoCo compiled: each
  // part's extent in the chassis frame, from geom_xpos/xmat and its size.
  World world(fsg());
  const mjModel* m = world.model();
  const mjData* d = world.data();
  const int chassis = mj_name2id(m, mjOBJ_BODY, CarNames::kChassis);
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> Rc(d->xmat + 9 * chassis);
  const Eigen::Vector3d pc(d->xpos[3 * chassis], d->xpos[3 * chassis + 1],
                           d->xpos[3 * chassis + 2]);
  const auto extent = [&](const char* name) {
    const int g = mj_name2id(m, mjOBJ_GEOM, name);
    EXPECT_GE(g, 0) << name;
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> Rg(d->geom_xmat + 9 * g);
    const Eigen::Vector3d p(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
    const Eigen::Vector3d size(m->geom_size[3 * g], m->geom_size[3 * g + 1],
                               m->geom_size[3 * g + 2]);
    // A box's half sizes; a cylinder's radius twice and half height (its local z axis).
    const Eigen::Vector3d half =
        m->geom_type[g] == mjGEOM_CYLINDER ? Eigen::Vector3d(size.x(), size.x(), size.y()) : size;
    const Eigen::Matrix3d R = Rc.transpose() * Rg;  // geom in the chassis frame
    const Eigen::Vector3d centre = Rc.transpose() * (p - pc);
    const Eigen::Vector3d reach = R.cwiseAbs() * half;
    return FootprintBox{(centre - reach).head<2>(), (centre + reach).head<2>()};
  };
  const std::vector<FootprintBox> want = {extent("chassis_shell"), extent("front_wing"),
                                          extent("tyre_fl"),       extent("tyre_fr"),
                                          extent("tyre_rl"),       extent("tyre_rr")};
  const std::vector<FootprintBox> got = car_footprint(CarParams{});
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_LT((got[i].min - want[i].min).norm(), 1e-6)
        << i << ": " << got[i].min.transpose() << " vs " << want[i].min.transpose();
    EXPECT_LT((got[i].max - want[i].max).norm(), 1e-6)
        << i << ": " << got[i].max.transpose() << " vs " << want[i].max.transpose();
  }
  // The rear wing is left out: its underside is above the big cone's top.
  const int rw = mj_name2id(m, mjOBJ_GEOM, "rear_wing");
  EXPECT_GT(d->geom_xpos[3 * rw + 2] - m->geom_size[3 * rw + 2] - pc.z(), 0.505);
  EXPECT_NEAR(cone_base_size(ConeType::kBlue), 0.228, 1e-12);
  EXPECT_NEAR(cone_base_size(ConeType::kBigOrange), 0.285, 1e-12);
}

using Mujoco = MujocoTest;

TEST_F(Mujoco, CompileErrorsThrowWithoutLogFile) {
  const auto log = std::filesystem::current_path() / "MUJOCO_LOG.TXT";
  std::filesystem::remove(log);
  EXPECT_THROW(load_model_from_string("<mujoco><worldbody><geom type=\"nonsense\"/></worldbody>"
                                      "</mujoco>"),
               MujocoError);
  EXPECT_THROW(mju_error("raised on purpose"), MujocoError);
  EXPECT_FALSE(std::filesystem::exists(log));
}

TEST_F(Mujoco, WarningsAreCollectedNotPrinted) {
  mju_warning("collected on purpose");
  const auto w = take_mujoco_warnings();
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("collected on purpose"), std::string::npos);
}

static constexpr char kFallingBox[] = R"(
<mujoco>
  <option timestep="0.001"/>
  <worldbody>
    <site name="fixed" pos="0 0 1"/>
    <body name="box" pos="0 0 2">
      <freejoint/>
      <geom type="box" size="0.1 0.1 0.1" mass="1"/>
      <site name="s"/>
    </body>
  </worldbody>
  <sensor><accelerometer site="s"/><accelerometer site="fixed"/></sensor>
</mujoco>)";

TEST_F(Mujoco, AccelerometerReadsSpecificForce) {
  ModelPtr m = load_model_from_string(kFallingBox);
  DataPtr d = make_data(m.get());
  for (int i = 0; i < 100; ++i) mj_step(m.get(), d.get());
  // Free fall: specific force 0. A site on the (static) world body reads +g, like an IMU
  // at rest (measured: MuJoCo 2.2.2 does report it; FACTS.md's "reads 0" is not so here).
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(d->sensordata[k], 0.0, 1e-9);
  EXPECT_NEAR(d->sensordata[3], 0.0, 1e-9);
  EXPECT_NEAR(d->sensordata[4], 0.0, 1e-9);
  EXPECT_NEAR(d->sensordata[5], 9.81, 1e-9);
}

// ------------------------------------------------------------------ World statics and GT

using WorldTest = MujocoTest;

TEST_F(WorldTest, RestingCarMatchesClosedFormStatics) {
  World world(make_acceleration());
  world.step_until(3.0);
  const GroundTruthSample& g = world.ground_truth();
  const CarParams& car = world.options().car;
  EXPECT_NEAR(g.speed, 0.0, 1e-3);
  EXPECT_NEAR(g.specific_force_imu.z(), 9.81, 0.02);
  EXPECT_NEAR(g.specific_force_imu.head<2>().norm(), 0.0, 0.02);
  EXPECT_NEAR(g.gyro_imu.norm(), 0.0, 1e-3);
  double total = 0.0;
  for (const auto& w : world.wheels()) {
    EXPECT_TRUE(w.in_contact);
    total += w.fz;
  }
  EXPECT_NEAR(total, car.total_mass() * 9.81, 0.01 * car.total_mass() * 9.81);
  EXPECT_NEAR(world.wheels()[0].fz, car.static_load_front(), 0.03 * car.static_load_front());
  EXPECT_NEAR(world.wheels()[3].fz, car.static_load_rear(), 0.03 * car.static_load_rear());
  // Spring preload puts the static ride height at the design point (q = 0).
  for (const auto& w : world.wheels()) EXPECT_NEAR(w.suspension, 0.0, 3e-3);
}

TEST_F(WorldTest, MountsAndExtrinsicFollowCarParams) {
  WorldOptions opt;
  opt.car.imu_mount = {{0.7, 0.05, 0.3}, {0.0, 0.0, 0.1}};
  opt.car.lidar_mount = {{1.6, 0.0, 0.4}, {0.0, 0.05, 0.0}};
  World world(make_acceleration(), opt);
  const Eigen::Isometry3d T = world.T_imu_lidar();
  const Eigen::Matrix3d R_imu(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()));
  const Eigen::Matrix3d R_lidar(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(T.linear().isApprox(R_imu.transpose() * R_lidar, 1e-9));
  EXPECT_TRUE(T.translation().isApprox(R_imu.transpose() * Eigen::Vector3d(0.9, -0.05, 0.1), 1e-9));
  const GroundTruthSample& g = world.ground_truth();
  EXPECT_TRUE((g.T_world_imu.inverse() * g.T_world_lidar).isApprox(T, 1e-9));
}

TEST_F(WorldTest, GroundTruthIsConsistentWithFiniteDifferences) {
  World world(make_acceleration());
  world.step_until(1.0);
  CarCommand cmd;
  cmd.throttle = 0.6;
  cmd.steer = 0.1;
  world.set_command(cmd);
  world.step_until(2.0);
  const double dt = world.timestep();
  GroundTruthSample a = world.ground_truth();
  world.step();
  GroundTruthSample b = world.ground_truth();
  world.step();
  GroundTruthSample c = world.ground_truth();
  EXPECT_NEAR(b.t - a.t, dt, 1e-12);
  // Central differences of pose and velocity against the reported rates.
  const Eigen::Vector3d v_fd =
      (c.T_world_imu.translation() - a.T_world_imu.translation()) / (2 * dt);
  EXPECT_LT((v_fd - b.v_world_imu).norm(), 0.01 * std::max(1.0, b.v_world_imu.norm()));
  const Eigen::Vector3d a_fd = (c.v_world_imu - a.v_world_imu) / (2 * dt);
  EXPECT_LT((a_fd - b.a_world_imu).norm(), 0.3)
      << a_fd.transpose() << " vs " << b.a_world_imu.transpose();
  const Eigen::AngleAxisd dR(a.T_world_imu.linear().transpose() * c.T_world_imu.linear());
  const Eigen::Vector3d w_fd = dR.axis() * dR.angle() / (2 * dt);
  EXPECT_LT((w_fd - b.w_imu).norm(), 1e-3 + 0.01 * b.w_imu.norm());
  EXPECT_LT((b.gyro_imu - b.w_imu).norm(), 1e-9);
  EXPECT_GT(b.speed, 3.0);
}

// The gyro against the poses' own central difference, while a scripted torque spins the car up
// (yaw acceleration ~100 rad/s^2). MuJoCo's semi-implicit Euler moves the pose at the rate of the
// step after t; a gyro that reads the rate at t (MuJoCo's gyro sensor) is off by
// dw/dt * dt / 2 = 0.035 rad/s here, 35x this test's tolerance (measured: 4e-6 rad/s).
TEST_F(WorldTest, GyroIsTheCentralDifferenceOfThePosesInASpin) {
  for (const bool isolated : {false, true}) {
    WorldOptions opt;
    opt.car.imu_isolator.enabled = isolated;
    World world(make_acceleration(), opt);
    CarCommand cmd;
    cmd.throttle = 0.5;
    world.set_command(cmd);
    world.step_until(1.5);
    cmd.external_torque_body = {0.0, 0.0, 12000.0};
    world.set_command(cmd);
    world.step_until(1.6);
    const double dt = world.timestep();
    double max_err = 0.0, max_lag = 0.0, max_v_err = 0.0, max_v_lag = 0.0;
    GroundTruthSample prev = world.ground_truth();
    world.step();
    GroundTruthSample now = world.ground_truth();
    for (int k = 0; k < 50; ++k) {
      world.step();
      const GroundTruthSample& next = world.ground_truth();
      const Eigen::AngleAxisd dR(prev.T_world_imu.linear().transpose() * next.T_world_imu.linear());
      // The central difference of the poses (the axis of a rotation is the same in the B
      // frames at t - dt and t, to first order).
      const Eigen::Vector3d w_fd = dR.axis() * dR.angle() / (2 * dt);
      max_err = std::max(max_err, (now.gyro_imu - w_fd).norm());
      max_lag = std::max(max_lag, (next.gyro_imu - now.gyro_imu).norm() / 2);
      const Eigen::Vector3d v_fd =
          (next.T_world_imu.translation() - prev.T_world_imu.translation()) / (2 * dt);
      max_v_err = std::max(max_v_err, (now.v_world_imu - v_fd).norm());
      max_v_lag = std::max(max_v_lag, (next.v_world_imu - now.v_world_imu).norm() / 2);
      prev = now;
      now = next;
    }
    EXPECT_GT(now.gyro_imu.z(), 3.0) << "the torque must spin the car";
    EXPECT_GT(max_lag, 0.03) << "the half-step term this test must see";
    EXPECT_LT(max_err, 1e-3) << "isolated " << isolated;
    // Velocity: the site's path is curved (jerk ~2 w dw/dt r ~ 1000 m/s^3), so the central
    // difference itself is off by jerk dt^2 / 6 ~ 2e-4 m/s; the half-step term is 0.005 m/s.
    EXPECT_GT(max_v_lag, 0.003);
    EXPECT_LT(max_v_err, 1e-3) << "isolated " << isolated;
  }
}

TEST_F(WorldTest, FrictionPatchLookup) {
  GroundFriction f;
  f.mu_default = 1.2;
  f.patches.push_back(FrictionPatch::rectangle({0, 0}, {10, 10}, 0.3));
  f.patches.push_back({{{5, 5}, {20, 5}, {5, 20}}, 0.1});  // a triangle, overrides
  EXPECT_EQ(f.mu_at({-1, 3}), 1.2);
  EXPECT_EQ(f.mu_at({2, 2}), 0.3);
  EXPECT_EQ(f.mu_at({6, 6}), 0.1);
  EXPECT_EQ(f.mu_at({15, 15}), 1.2);  // outside the triangle's hypotenuse
}

}  // namespace
}  // namespace limo::sim::world

namespace limo::sim::world {
namespace {

TEST(WorldInput, BadParametersAndCommandsThrow) {
  WorldOptions opt;
  opt.car.chassis_mass = -1.0;
  EXPECT_THROW(World(make_acceleration(), opt), std::invalid_argument);
  opt = {};
  opt.car.tire_rear.shape_c = 2.5;
  EXPECT_THROW(World(make_acceleration(), opt), std::invalid_argument);
  opt = {};
  opt.scene.timestep = 0.0;
  EXPECT_THROW(World(make_acceleration(), opt), std::invalid_argument);
  World world(make_acceleration());
  CarCommand cmd;
  cmd.steer = std::nan("");
  EXPECT_THROW(world.set_command(cmd), std::invalid_argument);
}

TEST(WorldInput, SameInputsGiveIdenticalGroundTruth) {
  auto run = [] {
    World world(make_acceleration());
    CarCommand cmd;
    cmd.throttle = 0.8;
    cmd.steer = 0.05;
    world.set_command(cmd);
    std::vector<double> out;
    for (int i = 0; i < 1500; ++i) {
      world.step();
      const auto& g = world.ground_truth();
      out.insert(out.end(), g.T_world_imu.data(), g.T_world_imu.data() + 16);
      out.insert(out.end(), g.specific_force_imu.data(), g.specific_force_imu.data() + 3);
    }
    return out;
  };
  EXPECT_EQ(run(), run());  // bitwise equal
}

}  // namespace
}  // namespace limo::sim::world
