// `limo odometry`'s replay of an exported log against the live lockstep run it came from, and
// the log reader against hand-written logs (bad files name the file and line).
#include "harness/log_replay.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "harness/exporter.hpp"
#include "harness/run_folder.hpp"
#include "harness/scenario.hpp"
#include "limo/sim/metrics/trajectory.hpp"
#include "limo/sim/metrics/trajectory_io.hpp"

namespace fs = std::filesystem;
namespace h = limo::sim::harness;
namespace m = limo::sim::metrics;

namespace {

const fs::path kRepo = LIMO_SOURCE_DIR;

fs::path scratch(const std::string& tag) {
  const fs::path d =
      fs::temp_directory_path() / ("limo_replay_test_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// The cones of a cone map's EUFS CSV (car_start left out), placed by T in x-y.
std::vector<Eigen::Vector2d> cone_positions(const fs::path& csv, const Eigen::Isometry3d& T) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  std::vector<Eigen::Vector2d> out;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string tag, x, y;
    std::getline(row, tag, ',');
    std::getline(row, x, ',');
    std::getline(row, y, ',');
    if (tag == "car_start") continue;
    out.push_back((T * Eigen::Vector3d(std::stod(x), std::stod(y), 0.0)).head<2>());
  }
  return out;
}

TEST(Replay, ReplayingARunsOwnExportReproducesTheLiveLockstepRun) {
  // The same scenario and seed: `limo run` (live) and `limo export` + replay. The core sees the
  // same samples, but point times pass through the log's float32 offsets from each sweep's
  // start (~4e-9 s) and the prior through calib.txt's 17 digits: the trajectories agree to
  // float rounding carried through the filter, far below the centimetre the criteria care about.
  const fs::path dir = scratch("live");
  const std::vector<std::string> sets = {"duration=4.5", "sensors.lidar.model=VLP-16"};
  const h::RunSetup setup = h::load_run_setup(kRepo / "scenarios/acceleration.yaml", sets);
  h::run_scenario(setup, dir / "live");
  h::export_scenario(setup, dir / "log");
  const limo::sim::sensors::KittiReader log(dir / "log");
  h::ReplayOptions options;
  options.core = setup.scenario.core;
  const h::ReplayResult r = h::replay_log(log, options);
  const m::Trajectory live = m::read_tum((dir / "live" / "est.tum").string());
  ASSERT_GE(live.size(), 100u);
  ASSERT_EQ(r.states.size(), live.size());
  // Live est.tum is in the true world; the replay in the core's frame: align the first poses.
  const Eigen::Isometry3d T = live.poses.front() * r.states.front().T_world_imu().inverse();
  double max_dp = 0.0, max_dt = 0.0;
  for (std::size_t i = 0; i < live.size(); ++i) {
    max_dt = std::max(max_dt, std::abs(live.stamps[i] - r.states[i].t));
    max_dp = std::max(
        max_dp,
        (live.poses[i].translation() - (T * r.states[i].T_world_imu()).translation()).norm());
  }
  std::printf("replay vs live: %zu states, max position difference %.3g m, max stamp %.3g s\n",
              live.size(), max_dp, max_dt);
  EXPECT_LT(max_dt, 1e-6);
  EXPECT_LT(max_dp, 1e-3);
  // The replay's products: its cone map (core frame) placed like its trajectory is the live
  // run's (true world), cone for cone.
  const h::Json j = h::write_replay_folder(log, r, options.core, dir / "replay");
  for (const char* f : {"map_fused.ply", "cones.csv", "cones.yaml"})
    EXPECT_TRUE(fs::is_regular_file(dir / "replay" / f)) << f;
  const std::vector<Eigen::Vector2d> live_cones =
      cone_positions(dir / "live" / "cones.csv", Eigen::Isometry3d::Identity());
  const std::vector<Eigen::Vector2d> replay_cones = cone_positions(dir / "replay" / "cones.csv", T);
  ASSERT_GE(live_cones.size(), 10u);
  ASSERT_EQ(replay_cones.size(), live_cones.size());
  EXPECT_EQ(j["cones"]["estimated"].get<std::size_t>(), live_cones.size());
  for (const Eigen::Vector2d& c : live_cones) {
    double best = 1e9;
    for (const Eigen::Vector2d& q : replay_cones) best = std::min(best, (q - c).norm());
    EXPECT_LT(best, 1e-3) << c.transpose();
  }
  EXPECT_TRUE(j["extrinsics"].contains("final_time_offset_s"));
  fs::remove_all(dir);
}

TEST(Replay, BadLogsNameTheFileAndLine) {
  const fs::path dir = scratch("bad");
  const auto error_of = [](const fs::path& d) -> std::string {
    try {
      limo::sim::sensors::KittiReader r(d);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(error_of(dir / "absent").find("not a log folder"), std::string::npos);
  std::ofstream(dir / "calib.txt") << "T_imu_lidar: 1 0 0 0 0 1 0 0 0 0 1\n";  // 11 numbers
  EXPECT_NE(error_of(dir).find("calib.txt:1"), std::string::npos) << error_of(dir);
  std::ofstream(dir / "calib.txt")
      << "T_imu_lidar: 1 0 0 0 0 1 0 0 0 0 1 0\nrotation_rate_hz: 10\n";
  std::ofstream(dir / "times.txt") << "0.0\n0.1\n0.05\n";
  EXPECT_NE(error_of(dir).find("times.txt:3: time going backwards"), std::string::npos)
      << error_of(dir);
  std::ofstream(dir / "times.txt") << "0.0\n0.1\n";
  std::ofstream(dir / "imu.csv")
      << "t,ax,ay,az,gx,gy,gz\n0.0,0,0,9.81,0,0,0\n0.0025,0,0,nan,0,0,0\n";
  EXPECT_NE(error_of(dir).find("imu.csv:3"), std::string::npos) << error_of(dir);
  fs::remove_all(dir);
}

}  // namespace
