// Odometry end to end on synthetic data: an analytic room with poles and boxes, a 32-beam
// 10 Hz spinning LiDAR (every ray at its own time) and exact IMU readings, along an
// aggressive run (20 m/s, 500 deg/s spin bursts). Also the input validation and the
// real-time rule.
#include "limo/odometry.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "limo/so3.hpp"
#include "synthetic.hpp"

namespace {

using namespace limo::synthetic;
using Eigen::Vector3d;

struct RunResult {
  double distance = 0, final_error = 0, max_error = 0, final_rot_error_deg = 0;
  limo::State last;
  limo::OdometryDiagnostics diag;
  limo::InputCounters counters;
  std::size_t map_points = 0;
  std::size_t slices = 0;
  std::vector<std::pair<double, double>> offsets;  ///< s: (state time, its time offset)
};

Eigen::Isometry3d make_pose(const Vector3d& rotvec, const Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = limo::so3::exp(rotvec);
  T.translation() = t;
  return T;
}

/// The core's extrinsic prior: the true mount, unless `prior` says otherwise.
limo::SensorSetup sensors_with_prior(const Eigen::Isometry3d& T_imu_lidar) {
  limo::SensorSetup s;
  s.p_imu_lidar = T_imu_lidar.translation();
  s.rotvec_imu_lidar = limo::so3::log(T_imu_lidar.linear());
  return s;
}

/// The LiDAR's clock against the IMU's (the simulator's FaultConfig convention): a point fired
/// at time t is stamped t + offset + 1e-6 drift_ppm t.
struct LidarClock {
  double offset = 0.0;  ///< s
  double drift_ppm = 0.0;
  double at(double t) const { return offset + 1e-6 * drift_ppm * t; }
};

RunResult run(limo::Params params, const limo::SensorSetup& sensors, double duration,
              const Eigen::Isometry3d& T_imu_lidar, Sway sway = {}, LidarClock clock = {},
              std::pair<double, double> imu_lost = {-1.0, -1.0}) {
  const Trajectory traj = racing_trajectory(1.0, 20.0, 500.0 * M_PI / 180.0, sway);
  const Scene scene = racing_scene();
  const SpinningLidar lidar;
  const std::vector<limo::ImuSample> imu = imu_stream(traj, 0.0, duration, 400.0);
  limo::Odometry odom(params, sensors);
  RunResult res;
  std::size_t next_imu = 0;
  std::vector<limo::State> states;
  const double chunk = 0.01;
  for (double t = 0.0; t < duration - 1e-9; t += chunk) {
    while (next_imu < imu.size() && imu[next_imu].t <= t + chunk) {
      const limo::ImuSample& s = imu[next_imu++];
      if (s.t < imu_lost.first || s.t > imu_lost.second) odom.add(s);
    }
    std::vector<limo::Point> pts = lidar.scan(scene, traj, T_imu_lidar, t, t + chunk);
    for (limo::Point& p : pts) p.t += clock.at(p.t);
    odom.add(pts);
    for (const limo::State& s : odom.step()) states.push_back(s);
  }
  EXPECT_GE(states.size(), 3u);
  res.slices = states.size();
  // The estimate's world is the IMU at start with z against gravity: align at the start.
  const limo::State& s0 = states.front();
  const Eigen::Isometry3d T_gt_est = traj.at(s0.t).T() * s0.T_world_imu().inverse();
  Vector3d prev = traj.at(s0.t).p;
  for (const limo::State& s : states) {
    const TruthSample g = traj.at(s.t);
    res.distance += (g.p - prev).norm();
    prev = g.p;
    const double err = (T_gt_est * s.p_world_imu - g.p).norm();
    res.max_error = std::max(res.max_error, err);
    res.final_error = err;
    res.final_rot_error_deg =
        Eigen::AngleAxisd(g.R.transpose() * T_gt_est.linear() * s.q_world_imu.toRotationMatrix())
            .angle() *
        180 / M_PI;
  }
  for (const limo::State& s : states) res.offsets.emplace_back(s.t, s.lidar_time_offset);
  res.last = states.back();
  res.diag = odom.diagnostics();
  res.counters = odom.counters();
  res.map_points = odom.map().size();
  return res;
}

struct E2eCase {
  const char* name;
  double final_dt;
  bool offline;
  limo::MapBackend backend = limo::MapBackend::kIkdTree;
};

class EndToEnd : public ::testing::TestWithParam<E2eCase> {};

TEST_P(EndToEnd, AggressiveRunDriftsLessThanHalfAPercent) {
  limo::Params p;
  p.odometry.final_dt = GetParam().final_dt;
  p.mapper.offline = GetParam().offline;
  p.mapper.backend = GetParam().backend;
  p.localizer.estimate_extrinsics = false;
  const Eigen::Isometry3d T_il = make_pose(Vector3d(0, 0, 0), Vector3d(0.3, 0.0, 0.5));
  const RunResult r = run(p, sensors_with_prior(T_il), 12.0, T_il);
  std::printf(
      "[%s] distance %.1f m, final error %.3f m (%.3f %%), max %.3f m, rot %.3f deg, updates %llu, "
      "degenerate %llu, unreliable %llu, map %zu\n",
      GetParam().name, r.distance, r.final_error, 100 * r.final_error / r.distance, r.max_error,
      r.final_rot_error_deg, (unsigned long long)r.diag.updates,
      (unsigned long long)r.diag.updates_degenerate, (unsigned long long)r.diag.updates_unreliable,
      r.map_points);
  EXPECT_GT(r.distance, 100.0);
  EXPECT_GT(r.slices, 100u);
  EXPECT_LT(r.final_error / r.distance, 0.005);
  EXPECT_LT(r.max_error / r.distance, 0.01);
  EXPECT_LT(r.final_rot_error_deg, 0.5);
  EXPECT_GT(r.diag.updates, r.diag.slices / 2);
  // Every stage ran and was timed; together they cover the measured processing time (the
  // per-slice total leaves out the diagnostics' own book-keeping, counted in `other`).
  const limo::StageSeconds& st = r.diag.stage_s;
  EXPECT_GT(st.predict, 0.0);
  EXPECT_GT(st.compensate, 0.0);
  EXPECT_GT(st.localize, 0.0);
  EXPECT_GT(st.map, 0.0);
  EXPECT_GE(st.predict + st.compensate + st.localize + st.map + st.other,
            r.diag.total_processing_s * (1.0 - 1e-12));
}
INSTANTIATE_TEST_SUITE_P(Schedules, EndToEnd,
                         ::testing::Values(E2eCase{"dt20ms_offline", 0.02, true},
                                           E2eCase{"dt5ms_offline", 0.005, true},
                                           E2eCase{"dt100ms_offline", 0.1, true},
                                           E2eCase{"dt20ms_online", 0.02, false},
                                           E2eCase{"dt20ms_offline_voxel_hash", 0.02, true,
                                                   limo::MapBackend::kVoxelHash}),
                         [](const auto& info) { return std::string(info.param.name); });

/// IMU lost for 0.5 s while the spin burst speeds up (6.2-6.7 s: 130 -> 500 deg/s). Holding
/// the last sample misses the rising rate; the LiDAR bridge (imu.bridge_with_lidar) follows it
/// from the registrations. Both against the analytic truth.
TEST(EndToEndImuLoss, LidarBridgeFollowsASpinUpWithoutTheImu) {
  const Eigen::Isometry3d T_il = make_pose(Vector3d(0, 0, 0), Vector3d(0.3, 0.0, 0.5));
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  const std::pair<double, double> lost{6.2, 6.7};
  const RunResult held = run(p, sensors_with_prior(T_il), 9.0, T_il, {}, {}, lost);
  p.imu.bridge_with_lidar = true;
  const RunResult bridged = run(p, sensors_with_prior(T_il), 9.0, T_il, {}, {}, lost);
  std::printf(
      "IMU lost 0.5 s in the spin-up: max error held %.3f m (rot %.2f deg), bridged %.3f m "
      "(rot %.2f deg)\n",
      held.max_error, held.final_rot_error_deg, bridged.max_error, bridged.final_rot_error_deg);
  EXPECT_GT(held.diag.updates, 0u);
  EXPECT_LT(bridged.max_error, 0.5 * held.max_error);
  EXPECT_LT(bridged.final_rot_error_deg, 0.5);
}

TEST(EndToEndBackends, VoxelHashRegistersLikeTheIkdTree) {
  // The same run on both map backends: the trajectories agree within a small share of the
  // distance, and the maps hold about as many points (the same downsampling; only what the
  // local box and the LRU keep could differ, and neither drops anything on this run).
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  const Eigen::Isometry3d T_il = make_pose(Vector3d(0, 0, 0), Vector3d(0.3, 0.0, 0.5));
  const RunResult ikd = run(p, sensors_with_prior(T_il), 12.0, T_il);
  p.mapper.backend = limo::MapBackend::kVoxelHash;
  const RunResult vox = run(p, sensors_with_prior(T_il), 12.0, T_il);
  const double apart = (ikd.last.p_world_imu - vox.last.p_world_imu).norm();
  std::printf(
      "ikd: final %.3f m, max %.3f m, map %zu; voxel hash: final %.3f m, max %.3f m, map "
      "%zu; final positions %.3f m apart\n",
      ikd.final_error, ikd.max_error, ikd.map_points, vox.final_error, vox.max_error,
      vox.map_points, apart);
  EXPECT_LT(apart, 0.002 * ikd.distance);
  EXPECT_NEAR(vox.final_error, ikd.final_error, 0.002 * ikd.distance);
  EXPECT_NEAR(vox.max_error, ikd.max_error, 0.002 * ikd.distance);
  EXPECT_NEAR(vox.final_rot_error_deg, ikd.final_rot_error_deg, 0.1);
  EXPECT_NEAR(double(vox.map_points), double(ikd.map_points), 0.05 * double(ikd.map_points));
}

TEST(OdometryInput, VoxelHashNeedsAPositiveMapVoxel) {
  limo::Params p;
  p.mapper.backend = limo::MapBackend::kVoxelHash;
  p.mapper.voxel = 0.0;
  try {
    limo::Odometry odom(p, limo::SensorSetup{});
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mapper.voxel"), std::string::npos) << e.what();
  }
}

struct ExtrinsicsRun {
  double rot_deg;
  Vector3d dp_cm;  // estimate - truth
};

/// Extrinsics started 5 deg and 10 cm off (both along fixed, mixed axes), estimated online.
ExtrinsicsRun run_extrinsics(limo::Params p, double duration, const Sway& sway) {
  const Eigen::Isometry3d T_true = make_pose(Vector3d(0.02, -0.01, 0.03), Vector3d(0.3, 0.05, 0.5));
  p.localizer.estimate_extrinsics = true;
  p.localizer.init_gravity_std = 0.5;
  // A calibration run: plain least squares. The robust kernel assumes a calibrated mount and
  // discounts the large residuals a 5 deg error gives: measured 0.64 deg after 30 s with it.
  p.localizer.robust_scale = 0.0;
  const Vector3d rot_err = Vector3d(1, 1, -1).normalized() * (5.0 * M_PI / 180);
  const Vector3d pos_err = Vector3d(0.06, -0.06, 0.05).normalized() * 0.10;
  limo::SensorSetup prior;
  prior.rotvec_imu_lidar = limo::so3::log(T_true.linear() * limo::so3::exp(rot_err));
  prior.p_imu_lidar = T_true.translation() + pos_err;
  const RunResult r = run(p, prior, duration, T_true, sway);
  ExtrinsicsRun e;
  e.rot_deg = Eigen::AngleAxisd(T_true.linear().transpose() * r.last.q_imu_lidar.toRotationMatrix())
                  .angle() *
              180 / M_PI;
  e.dp_cm = 100 * (r.last.p_imu_lidar - T_true.translation());
  std::printf(
      "extrinsics after %.0f s: %.3f deg; translation error x %.2f y %.2f z %.2f cm "
      "(from 5 deg, 10 cm: x 6.09 y -6.09 z 5.08 cm)\n",
      duration, e.rot_deg, e.dp_cm.x(), e.dp_cm.y(), e.dp_cm.z());
  return e;
}

TEST(EndToEndExtrinsics, ConvergeFromFiveDegreesAndTenCentimetres) {
  // The racing run: a car's yaw, its few degrees of roll and pitch.
  const ExtrinsicsRun e = run_extrinsics(limo::Params{}, 30.0, Sway{});
  // Measured: 0.46 deg after 30 s; x/y within 0.3 cm.
  EXPECT_LT(e.rot_deg, 0.5);
  EXPECT_LT(e.dp_cm.head<2>().norm(), 2.0);
  // The vertical lever arm is unobservable on a planar trajectory (a yaw rotation does not
  // move a vertical offset, and the car barely rolls or pitches): it stays near its prior
  // error (measured 7.0 cm) and only shifts map and trajectory by a constant height.
  EXPECT_LT(std::abs(e.dp_cm.z()), 10.0);
}

TEST(EndToEndExtrinsics, CalibrationSwaysRecoverTheLeverArmHeight) {
  // A calibration run: the same lap with the body swung in roll (up to 23 deg, 1 Hz) and pitch
  // (up to 17 deg, 0.8 Hz), which tilts the vertical lever arm and so makes it observable.
  Sway sway;
  sway.roll = 0.2;
  sway.roll_w = 6.0;
  sway.pitch = 0.15;
  sway.pitch_w = 5.0;
  limo::Params p;
  p.localizer.lever_arm_start_coupling = true;
  const ExtrinsicsRun e = run_extrinsics(p, 15.0, sway);
  // Measured: 0.16 deg, (0.21, -0.24, -0.71) cm after 15 s. Without the start coupling the
  // first update pins the lever arm to its prior and the height only creeps: 2.5 cm.
  EXPECT_LT(e.rot_deg, 0.5);
  EXPECT_LT(e.dp_cm.norm(), 2.0);
}

struct OffsetCase {
  const char* name;
  double offset;  // s, LiDAR clock minus IMU clock
};

class TimeOffset : public ::testing::TestWithParam<OffsetCase> {};

TEST_P(TimeOffset, IsRecoveredToHalfAMillisecondWhileDriving) {
  // The aggressive run with LiDAR stamps off the IMU's clock by +-5 / +-20 ms, estimated from a
  // zero prior (the default std, 10 ms). The first map is built at standstill, where an offset does
  // nothing; it becomes observable as the car accelerates and turns.
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  p.localizer.estimate_time_offset = true;
  const Eigen::Isometry3d T_il = make_pose(Vector3d(0, 0, 0), Vector3d(0.3, 0.0, 0.5));
  const double offset = GetParam().offset;
  const RunResult r = run(p, sensors_with_prior(T_il), 12.0, T_il, Sway{}, LidarClock{offset});
  const double err = r.last.lidar_time_offset - offset;
  double settled = 0.0;  // s, from when on the estimate stays within 0.5 ms
  for (const auto& [t, estimate] : r.offsets) {
    if (std::abs(estimate - offset) >= 5e-4) settled = t;
  }
  std::printf(
      "[%s] offset %+.1f ms: estimate %+.3f ms (error %+.3f ms, std %.3f ms), within 0.5 ms from "
      "t = %.2f s; final error %.3f m (%.3f %%), max %.3f m, rot %.3f deg\n",
      GetParam().name, 1e3 * offset, 1e3 * r.last.lidar_time_offset, 1e3 * err,
      1e3 * r.diag.lidar_time_offset_std, settled, r.final_error, 100 * r.final_error / r.distance,
      r.max_error, r.final_rot_error_deg);
  EXPECT_LT(std::abs(err), 5e-4);
  EXPECT_LT(settled, 6.0);  // before the first spin burst (t = 6 s) and staying there
  EXPECT_LT(r.diag.lidar_time_offset_std, 5e-4);
  EXPECT_LT(r.final_error / r.distance, 0.005);
  EXPECT_LT(r.final_rot_error_deg, 0.5);
}
INSTANTIATE_TEST_SUITE_P(Offsets, TimeOffset,
                         ::testing::Values(OffsetCase{"plus5ms", 0.005},
                                           OffsetCase{"minus5ms", -0.005},
                                           OffsetCase{"plus20ms", 0.020},
                                           OffsetCase{"minus20ms", -0.020}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(TimeOffset, TrustedStampsTwentyMillisecondsOffDrift) {
  // The control: the same 20 ms taken as given. 500 deg/s for 20 ms is 10 deg of heading.
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  p.localizer.estimate_time_offset = false;
  const Eigen::Isometry3d T_il = make_pose(Vector3d(0, 0, 0), Vector3d(0.3, 0.0, 0.5));
  const RunResult r = run(p, sensors_with_prior(T_il), 12.0, T_il, Sway{}, LidarClock{0.020});
  std::printf(
      "offset +20 ms, not estimated: final error %.3f m (%.3f %%), max %.3f m, rot %.3f deg\n",
      r.final_error, 100 * r.final_error / r.distance, r.max_error, r.final_rot_error_deg);
  // Measured: max 0.42 m, 0.58 deg at the end; estimated (above): 0.004 m, 0.004 deg.
  EXPECT_GT(r.max_error, 0.1);
  EXPECT_GT(r.final_rot_error_deg, 0.2);
}

struct DriftCase {
  const char* name;
  double ppm;             // LiDAR clock rate error
  double random_walk;     // s/sqrt(s), LocalizerParams::time_offset_random_walk
  double worst_after_3s;  // s, bound on |estimate - truth| once settled
};

class ClockDrift : public ::testing::TestWithParam<DriftCase> {};

TEST_P(ClockDrift, IsFollowedAsARandomWalkOnTheOffset) {
  // A LiDAR clock 5 ms late at t = 0 and running fast or slow: the filter has no rate state, its
  // offset follows the drift as a random walk. Three laps of the racing run (30 s). An offset
  // shows only when the motion changes (the launch, the spin bursts at 6 and 9 s); in between,
  // on the steady ellipse, the estimate holds and the drift runs ahead of it: the density must
  // let the next manoeuvre catch up.
  const DriftCase c = GetParam();
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  p.localizer.estimate_time_offset = true;
  p.localizer.time_offset_random_walk = c.random_walk;
  const Eigen::Isometry3d T_il = make_pose(Vector3d(0, 0, 0), Vector3d(0.3, 0.0, 0.5));
  const LidarClock clock{0.005, c.ppm};
  const RunResult r = run(p, sensors_with_prior(T_il), 30.0, T_il, Sway{}, clock);
  double worst = 0.0;
  for (const auto& [t, estimate] : r.offsets) {
    if (t >= 3.0) worst = std::max(worst, std::abs(estimate - clock.at(t)));  // settled (above)
  }
  const double final_err = r.last.lidar_time_offset - clock.at(r.last.t);
  std::printf(
      "[%s] %+.0f ppm, random walk %.0e s/sqrt(s): offset %.2f -> %.2f ms, worst error "
      "after 3 s %.3f ms, final %+.3f ms; final position error %.3f m, rot %.3f deg\n",
      c.name, c.ppm, c.random_walk, 1e3 * clock.at(0.0), 1e3 * clock.at(30.0), 1e3 * worst,
      1e3 * final_err, r.final_error, r.final_rot_error_deg);
  EXPECT_LT(worst, c.worst_after_3s);
  EXPECT_LT(std::abs(final_err), 5e-4);
  EXPECT_LT(r.final_error / r.distance, 0.005);
}
// Measured worst errors after 3 s: 10 ppm with the default density 0.26 ms; 100 ppm with it
// 1.9 ms (the estimate falls behind in steady cornering), with 1e-3 0.59 ms (-100 ppm: 0.32 ms).
INSTANTIATE_TEST_SUITE_P(
    Rates, ClockDrift,
    ::testing::Values(DriftCase{"plus10ppm_default", 10.0,
                                limo::LocalizerParams{}.time_offset_random_walk, 5e-4},
                      DriftCase{"plus100ppm", 100.0, 1e-3, 7.5e-4},
                      DriftCase{"minus100ppm", -100.0, 1e-3, 7.5e-4}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(OdometryMapping, UnmatchedSlicesAreMappedOnlyAfterTheConfiguredStarvation) {
  // No point ever finds neighbours (the neighbour radius is 1 mm), so every update is
  // skipped: by default the map keeps its first rotation only; with map_unmatched_after the
  // slices are mapped with the prediction once updates have been missing that long.
  const Eigen::Isometry3d T_il = make_pose(Vector3d(0, 0, 0), Vector3d(0.3, 0.0, 0.5));
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  p.localizer.max_neighbour_distance = 1e-3;
  const RunResult never = run(p, sensors_with_prior(T_il), 3.0, T_il);
  p.odometry.map_unmatched_after = 0.5;
  const RunResult late = run(p, sensors_with_prior(T_il), 3.0, T_il);
  EXPECT_EQ(never.diag.updates, 0u);
  EXPECT_EQ(late.diag.updates, 0u);
  // Rotations mapped: the first one, then (late) each one that ends after 0.5 s of skips.
  EXPECT_GT(late.map_points, 3 * never.map_points / 2);
  EXPECT_GT(never.diag.updates_unreliable, 0u);
  EXPECT_LT(late.diag.updates_unreliable, never.diag.updates_unreliable);
}

TEST(OdometryMapping, APointReachesTheMapOneRotationAfterItWasTaken) {
  // At rest, every slice mapped (map_unmatched_after = 0, nothing ever matches): a marker point
  // taken at t_marker must be absent from the map until one rotation period has passed since,
  // and present right after.
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  p.localizer.max_neighbour_distance = 1e-3;
  p.odometry.map_unmatched_after = 0.0;
  const limo::SensorSetup sensors;  // LiDAR = IMU frame
  limo::Odometry odom(p, sensors);
  const double period = sensors.lidar_sweep_period, t_marker = 1.20055;
  const Vector3d marker(40.0, 3.0, 5.0);  // LiDAR = IMU frame, world = that frame at rest
  bool seen_early = false, seen_late = false;
  double t_last = 0.0, t_imu = 0.0;
  for (int ms = 0; ms < 2000; ++ms) {
    const double t0 = 0.001 * ms;
    for (; t_imu <= t0 + 1e-9; t_imu += 0.0025) {  // 400 Hz, at rest
      odom.add(limo::ImuSample{t_imu, Vector3d(0, 0, 9.81), Vector3d::Zero()});
    }
    std::vector<limo::Point> pts;  // in time order, the marker among them
    for (int i = 0; i < 10; ++i) {
      limo::Point q;
      q.x = float(2.0 + 0.5 * i);
      q.y = float(0.1 * (ms % 50));
      q.z = -0.5f;
      q.t = t0 + 1e-4 * (i + 1);
      pts.push_back(q);
      if (i == 4 && std::abs(t0 + 5.5e-4 - t_marker) < 1e-9) {
        q.x = float(marker.x());
        q.y = float(marker.y());
        q.z = float(marker.z());
        q.t = t_marker;
        pts.push_back(q);
      }
    }
    odom.add(pts);
    for (const limo::State& x : odom.step()) t_last = x.t;
    if (!odom.initialized() || t_last < t_marker) continue;
    bool present = false;
    for (const Eigen::Vector3f& m : odom.map().points()) {
      present = present || (m.cast<double>() - marker).norm() < 1e-3;
    }
    if (t_last < t_marker + period - 1e-6) seen_early = seen_early || present;
    if (t_last >= t_marker + period + p.odometry.final_dt) seen_late = seen_late || present;
  }
  ASSERT_GT(t_last, t_marker + 2 * period);
  EXPECT_FALSE(seen_early) << "mapped before a rotation had passed";
  EXPECT_TRUE(seen_late) << "not mapped a rotation (and a slice) later";
}

TEST(OdometryInput, KeepEveryKeepsEveryNthPointInRange) {
  // 100 points in range and 10 out of range (0.5 m, under min_range), interleaved: with
  // keep_every 4, points 0, 4, 8, ... of the in-range ones are kept: 25 of 100.
  limo::Params p;
  p.preprocess.keep_every = 4;
  p.imu.init_duration = 0.0;  // started by the first IMU sample, at t = 0
  limo::Odometry odom(p);
  odom.add(limo::ImuSample{0.0, Vector3d(0, 0, 9.81), Vector3d::Zero()});
  std::vector<limo::Point> pts;
  for (int i = 0; i < 110; ++i) {
    limo::Point q;
    q.x = i % 11 == 10 ? 0.5f : 5.0f;
    q.t = 1e-3 * (i + 1);
    pts.push_back(q);
  }
  odom.add(pts);
  EXPECT_EQ(odom.counters().points_out_of_range, 10u);
  EXPECT_EQ(odom.counters().points_accepted, 25u);
  EXPECT_EQ(odom.counters().points_not_kept, 75u);
}

TEST(OdometryInput, KeepEveryCountsFromTheStartWhateverCameBefore) {
  // Two cores see the same points after the start (t_start = 0.2 s); one also saw 7 points
  // before it (a log that begins earlier). The points kept after the start are the same:
  // the 1st, 5th, 9th, ... of the 40 after it.
  limo::Params p;
  p.preprocess.keep_every = 4;
  p.imu.init_duration = 0.1;
  const auto feed = [&](limo::Odometry& odom, bool early_points) {
    odom.add(limo::ImuSample{0.1, Vector3d(0, 0, 9.81), Vector3d::Zero()});
    if (early_points) {
      std::vector<limo::Point> early(7);
      for (int i = 0; i < 7; ++i) {
        early[i].x = 5.0f;
        early[i].t = 0.1 + 0.01 * (i + 1);
      }
      odom.add(early);
    }
    odom.add(limo::ImuSample{0.2, Vector3d(0, 0, 9.81), Vector3d::Zero()});  // starts here
    std::vector<limo::Point> after(40);
    for (int i = 0; i < 40; ++i) {
      after[i].x = 5.0f + 0.1f * float(i);
      after[i].t = 0.2 + 1e-3 * (i + 1);
    }
    odom.add(after);
  };
  limo::Odometry with(p), without(p);
  feed(with, true);
  feed(without, false);
  EXPECT_EQ(with.counters().points_before_start, 7u);
  EXPECT_EQ(without.counters().points_before_start, 0u);
  EXPECT_EQ(with.counters().points_not_kept, 30u);
  EXPECT_EQ(without.counters().points_not_kept, 30u);
  EXPECT_EQ(with.counters().points_accepted - with.counters().points_before_start, 10u);
  EXPECT_EQ(without.counters().points_accepted, 10u);
}

TEST(OdometrySlices, SlicePerRotationUpdatesOncePerSweepPeriod) {
  // 3 s of a drive: after the 0.5 s start-up, slices of one 0.1 s rotation each (25), where the
  // default schedule gives 0.1, 0.05 then 0.02 s slices (5 + 10 + 75).
  const Eigen::Isometry3d T_il = make_pose(Vector3d::Zero(), Vector3d(0.3, 0.0, 0.5));
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  const RunResult schedule = run(p, sensors_with_prior(T_il), 3.0, T_il);
  p.odometry.slice_per_rotation = true;
  const RunResult per_rotation = run(p, sensors_with_prior(T_il), 3.0, T_il);
  EXPECT_NEAR(double(per_rotation.diag.slices), 25.0, 1.0);
  EXPECT_NEAR(double(schedule.diag.slices), 90.0, 2.0);
  EXPECT_LT(per_rotation.final_error, 0.1);
}

TEST(OdometryInput, BadSamplesAreRejectedAndCounted) {
  limo::Odometry odom;
  std::vector<std::string> log;
  odom.set_logger([&](const std::string& s) { log.push_back(s); });
  limo::Point early;
  early.x = 5;
  early.t = 0.0;
  odom.add(std::span<const limo::Point>(&early, 1));  // before any IMU sample
  limo::ImuSample u;
  u.t = 0.0;
  u.acc = Vector3d(0, 0, 9.81);
  odom.add(u);
  odom.add(u);  // same time: backwards
  limo::ImuSample bad = u;
  bad.t = 0.01;
  bad.gyr.x() = std::nan("");
  odom.add(bad);
  limo::Point nanp;
  nanp.x = std::nanf("");
  nanp.t = 0.01;
  odom.add(std::span<const limo::Point>(&nanp, 1));
  limo::Point a = early, b = early;
  a.t = 0.02;
  b.t = 0.015;
  const limo::Point ab[] = {a, b};
  odom.add(ab);
  const limo::InputCounters& c = odom.counters();
  EXPECT_EQ(c.points_before_imu, 1u);
  EXPECT_EQ(c.imu_backwards, 1u);
  EXPECT_EQ(c.imu_nonfinite, 1u);
  EXPECT_EQ(c.points_nonfinite, 1u);
  EXPECT_EQ(c.points_backwards, 1u);
  EXPECT_EQ(c.points_accepted, 1u);
  EXPECT_EQ(log.size(), 5u);
  EXPECT_TRUE(odom.step().empty());  // not initialised yet: nothing, and no crash
}

TEST(OdometryInput, InvalidParametersNameTheField) {
  const auto message = [](const limo::Params& p, const limo::SensorSetup& s) -> std::string {
    try {
      limo::Odometry odom(p, s);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no exception";
  };
  limo::SensorSetup no_period;
  no_period.lidar_sweep_period = 0.0;
  EXPECT_NE(message({}, no_period).find("lidar_sweep_period"), std::string::npos);
  limo::SensorSetup nan_prior;
  nan_prior.p_imu_lidar.x() = std::nan("");
  EXPECT_NE(message({}, nan_prior).find("extrinsic prior"), std::string::npos);
  limo::Params bad_gate;
  bad_gate.preprocess.max_range = bad_gate.preprocess.min_range;
  EXPECT_NE(message(bad_gate, {}).find("preprocess.min_range"), std::string::npos);
  limo::Params short_horizon;
  short_horizon.accumulator.horizon = 0.15;  // < two 0.1 s rotations
  EXPECT_NE(message(short_horizon, {}).find("accumulator.horizon"), std::string::npos);
  limo::Params no_prior;
  no_prior.localizer.init_time_offset_std = 0.0;
  EXPECT_NE(message(no_prior, {}).find("localizer.init_time_offset_std"), std::string::npos);
  limo::Params bad_walk;
  bad_walk.localizer.time_offset_random_walk = -1e-4;
  EXPECT_NE(message(bad_walk, {}).find("localizer.time_offset_random_walk"), std::string::npos);
  limo::SensorSetup nan_offset;
  nan_offset.lidar_time_offset = std::nan("");
  EXPECT_NE(message({}, nan_offset).find("lidar_time_offset"), std::string::npos);
  limo::SensorSetup huge_offset;
  huge_offset.lidar_time_offset = 0.6;  // beyond half the 1 s horizon
  EXPECT_NE(message({}, huge_offset).find("lidar_time_offset"), std::string::npos);
}

TEST(OdometryRealtime, SlowProcessingDropsPointsButKeepsTracking) {
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  p.odometry.realtime = true;
  p.odometry.cpu_time_scale = 2.0;  // emulate a CPU 2x slower than this one
  const Eigen::Isometry3d T_il = make_pose(Vector3d::Zero(), Vector3d(0.3, 0.0, 0.5));
  const RunResult r = run(p, sensors_with_prior(T_il), 8.0, T_il);
  std::printf(
      "realtime: %zu slices, mean %.2f ms, dropped %llu points, %llu late slices, error %.3f m "
      "over %.1f m\n",
      r.slices, 1e3 * r.diag.total_processing_s / double(r.diag.slices),
      (unsigned long long)r.counters.points_dropped_realtime,
      (unsigned long long)r.diag.slices_realtime_late, r.final_error, r.distance);
  EXPECT_GT(r.counters.points_dropped_realtime, 0u);
  EXPECT_GT(r.diag.slices_realtime_late, 0u);
  // Wall-clock driven (the machine may be loaded): only the rule's invariants and tracking.
  EXPECT_LT(r.final_error / r.distance, 0.05);
}

}  // namespace

namespace {

TEST(OdometryOutput, ImuRateStatesBetweenCorrections) {
  limo::Params p;
  p.localizer.estimate_extrinsics = false;
  p.odometry.output_imu_rate = true;
  const Eigen::Isometry3d T_il = make_pose(Vector3d::Zero(), Vector3d(0.3, 0.0, 0.5));
  const RunResult r = run(p, sensors_with_prior(T_il), 3.0, T_il);
  // 400 Hz IMU after the 0.5 s start-up, plus one state per slice end.
  EXPECT_GT(r.slices, std::size_t(0.95 * 400 * 2.4));
  EXPECT_LT(r.final_error, 0.05);
}

}  // namespace
