// The run loop end to end on a short scenario: the run folder holds every DESIGN.md file and
// metrics.json field; the same scenario and seed give identical figures; the origin alignment
// of the estimate is checked against a closed-form case.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "../common/mujoco_test.hpp"
#include "harness/exporter.hpp"
#include "harness/run_folder.hpp"
#include "harness/run_metrics.hpp"
#include "harness/scenario.hpp"
#include "harness/summary.hpp"
#include "limo/sim/sensors/embree_scene.hpp"

namespace fs = std::filesystem;
namespace h = limo::sim::harness;

namespace {

const fs::path kRepo = LIMO_SOURCE_DIR;

/// A short straight-line run: 1.3 s start-up, then ~3 s of acceleration, VLP-16.
h::RunSetup short_scenario() {
  return h::load_run_setup(kRepo / "scenarios/acceleration.yaml",
                           std::vector<std::string>{"duration=4.5", "sensors.lidar.model=VLP-16"});
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

class ShortRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: ctest runs each test of this suite in its own process, in parallel.
    dir_ =
        new fs::path(fs::temp_directory_path() / ("limo_run_test_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    first_ = new h::RunOutcome(h::run_scenario(short_scenario(), *dir_ / "a"));
    second_ = new h::RunOutcome(h::run_scenario(short_scenario(), *dir_ / "b"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete first_;
    delete second_;
    delete dir_;
  }
  static fs::path* dir_;
  static h::RunOutcome* first_;
  static h::RunOutcome* second_;
};
fs::path* ShortRun::dir_ = nullptr;
h::RunOutcome* ShortRun::first_ = nullptr;
h::RunOutcome* ShortRun::second_ = nullptr;

TEST_F(ShortRun, RunFolderHoldsEveryFile) {
  for (const char* f :
       {"metrics.json", "gt.tum", "est.tum", "map.ply", "map_fused.ply", "cones.csv", "cones.yaml",
        "run.log", "scenario.yaml", "timeseries.csv", "updates.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(*dir_ / "a" / f)) << f;
  }
}

TEST_F(ShortRun, MetricsJsonHasEveryDesignField) {
  // The list of DESIGN.md "Command line and results", written out independently here.
  const h::Json m = h::Json::parse(read(*dir_ / "a/metrics.json"));
  for (const char* k :
       {"scenario", "seed", "sim_duration_s", "distance_m", "pass", "criteria", "failures"}) {
    EXPECT_TRUE(m.contains(k)) << k;
  }
  const std::map<std::string, std::vector<std::string>> blocks = {
      {"gt", {"peak_speed_mps", "peak_yaw_rate_dps", "speed_at_peak_yaw_mps"}},
      {"error",
       {"seed_relative_pct", "ate_rmse_m", "rpe_1s_trans_m", "rpe_1s_rot_deg",
        "kitti_short_trans_pct", "kitti_short_rot_deg_per_m", "final_pos_err_m", "max_pos_err_m",
        "max_yaw_err_deg"}},
      {"map",
       {"points", "rms_to_surface_m", "p95_to_surface_m", "registration_samples",
        "registration_rms_m", "registration_p95_m", "fused_points", "fused_rms_to_surface_m",
        "fused_p95_to_surface_m"}},
      {"cones",
       {"pos_err_p50_m", "pos_err_p95_m", "recall", "false_cones", "colour_accuracy", "estimated",
        "visible", "matched", "confusion"}},
      {"track_limits",
       {"lateral_err_p95_m", "crossings_gt", "crossings_detected", "crossings_false",
        "crossings_missed", "cone_hits"}},
      {"timing",
       {"core_cpu_s", "core_wall_s", "core_realtime_factor", "run_wall_s", "run_realtime_factor",
        "update_ms_p50", "update_ms_p99", "state_rate_hz", "dropped_slices", "peak_rss_mb",
        "rss_end_mb", "record_end_mb", "rss_growth_mb_per_km", "rss_net_growth_mb_per_km"}},
      {"inputs",
       {"lidar_points", "lidar_points_used", "imu_samples", "lidar_lost_s", "imu_lost_s"}}};
  for (const auto& [block, keys] : blocks) {
    ASSERT_TRUE(m.contains(block)) << block;
    for (const std::string& k : keys) EXPECT_TRUE(m[block].contains(k)) << block << "." << k;
  }
  EXPECT_EQ(m["scenario"], "acceleration");
  EXPECT_TRUE(m["pass"].is_boolean());
  EXPECT_EQ(m["criteria"], 5);  // scenarios/acceleration.yaml's five
  EXPECT_GT(m["distance_m"].get<double>(), 10.0);
  EXPECT_GT(m["map"]["points"].get<double>(), 1000.0);
  EXPECT_GT(m["inputs"]["imu_samples"].get<double>(), 0.9 * 400 * (4.5 - 0.3));
  // The core's CPU time (one thread's clock) cannot exceed the wall time of its calls.
  const double cpu = m["timing"]["core_cpu_s"].get<double>();
  EXPECT_GT(cpu, 0.0);
  EXPECT_LE(cpu, m["timing"]["core_wall_s"].get<double>() + 1e-3);
}

TEST_F(ShortRun, SameScenarioAndSeedGiveIdenticalFigures) {
  const h::Json& a = first_->metrics;
  const h::Json& b = second_->metrics;
  for (const char* block : {"gt", "error", "map", "cones", "track_limits", "inputs"}) {
    EXPECT_EQ(a[block].dump(), b[block].dump()) << block;
  }
  EXPECT_EQ(read(*dir_ / "a/est.tum"), read(*dir_ / "b/est.tum"));
  EXPECT_EQ(read(*dir_ / "a/map.ply"), read(*dir_ / "b/map.ply"));
  EXPECT_EQ(read(*dir_ / "a/map_fused.ply"), read(*dir_ / "b/map_fused.ply"));
  EXPECT_EQ(read(*dir_ / "a/cones.csv"), read(*dir_ / "b/cones.csv"));
}

TEST_F(ShortRun, MapPlyIsBinaryLittleEndianWithTheCountedVertices) {
  const std::string ply = read(*dir_ / "a/map.ply");
  const std::size_t end = ply.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  EXPECT_EQ(ply.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  const std::size_t at = ply.find("element vertex ");
  const std::size_t n = std::stoul(ply.substr(at + 15));
  EXPECT_EQ(n, first_->metrics["map"]["points"].get<std::size_t>());
  EXPECT_EQ(ply.size() - (end + 11), n * 12);
}

TEST_F(ShortRun, TimeseriesFollowsTheReportContract) {
  std::ifstream in(*dir_ / "a/timeseries.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "t,speed_mps,yaw_rate_dps,pos_err_m,yaw_err_deg,err_x_m,err_y_m,err_z_m,"
            "err_roll_deg,err_pitch_deg,lateral_err_m,rss_mb");
  // The resident set column: this very process' memory, a few tens of MB or more.
  std::string row;
  ASSERT_TRUE(std::getline(in, row));
  const double rss = std::stod(row.substr(row.rfind(',') + 1));
  EXPECT_GT(rss, 10.0) << row;
  EXPECT_LE(rss, first_->metrics["timing"]["peak_rss_mb"].get<double>() + 1.0) << row;
  std::ifstream up(*dir_ / "a/updates.csv");
  std::getline(up, header);
  EXPECT_EQ(header,
            "t,latency_ms,iterations,matches,degenerate_dirs,residual_m,points,"
            "corr_rx_deg,corr_ry_deg,corr_rz_deg,corr_x_m,corr_y_m,corr_z_m,"
            "vel_x_mps,vel_y_mps,vel_z_mps,bias_acc_x,bias_acc_y,bias_acc_z,bias_gyr_x,"
            "bias_gyr_y,bias_gyr_z");
  // The filter's velocity in the last update row against the true speed at the end of the
  // time series (the run ends driving straight at a steady speed).
  std::string last, line;
  while (std::getline(up, line)) last = line;
  std::vector<double> f;
  for (std::size_t a = 0, b; a <= last.size(); a = b + 1) {
    b = last.find(',', a);
    if (b == std::string::npos) b = last.size();
    f.push_back(std::stod(last.substr(a, b - a)));
  }
  ASSERT_EQ(f.size(), 22u) << last;
  std::string ts_last;
  while (std::getline(in, line)) ts_last = line;
  const double true_speed = std::stod(ts_last.substr(ts_last.find(',') + 1));
  EXPECT_NEAR(std::hypot(f[13], f[14]), true_speed, 0.1) << last << "\n" << ts_last;
}

TEST(TimeOffsetRun, TimeseriesAndMetricsCarryTheEstimateAndTheTrueClockOffset) {
  // The short run with the LiDAR clock 5 ms late and 100 ppm fast, the offset estimated: the
  // time series gets the estimate, its std and the true offset (5 ms + 1e-4 t, closed form);
  // without estimation the columns are left out.
  const fs::path dir =
      fs::temp_directory_path() / ("limo_run_test_offset_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::vector<std::string> sets = {"duration=4.5", "sensors.lidar.model=VLP-16",
                                         "faults.lidar_time_offset=0.005",
                                         "faults.lidar_clock_drift_ppm=100"};
  std::vector<std::string> on = sets;
  on.push_back("core.localizer.estimate_time_offset=true");
  const h::RunOutcome est =
      h::run_scenario(h::load_run_setup(kRepo / "scenarios/acceleration.yaml", on), dir / "on");
  std::ifstream in(dir / "on/timeseries.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "t,speed_mps,yaw_rate_dps,pos_err_m,yaw_err_deg,err_x_m,err_y_m,err_z_m,"
            "err_roll_deg,err_pitch_deg,lateral_err_m,time_offset_est_s,time_offset_std_s,"
            "time_offset_true_s,rss_mb");
  int rows = 0;
  double first_est = 1.0, first_std = 0.0, last_std = 1.0;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 15u) << line;
    EXPECT_NEAR(v[13], 0.005 + 1e-4 * v[0], 1e-7) << line;
    if (rows++ == 0) {
      first_est = v[11];
      first_std = v[12];
    }
    last_std = v[12];
  }
  EXPECT_GT(rows, 100);
  EXPECT_DOUBLE_EQ(first_est, 0.0);  // the prior
  EXPECT_NEAR(first_std, limo::LocalizerParams{}.init_time_offset_std, 1e-7);
  EXPECT_LT(last_std, 0.5 * first_std);  // the launch observes it
  const h::Json& x = est.metrics["extrinsics"];
  for (const char* k :
       {"final_time_offset_s", "final_time_offset_err_s", "final_time_offset_std_s"})
    EXPECT_TRUE(x.contains(k) && x[k].is_number()) << k;
  const h::RunOutcome off =
      h::run_scenario(h::load_run_setup(kRepo / "scenarios/acceleration.yaml", sets), dir / "off");
  std::ifstream plain(dir / "off/timeseries.csv");
  std::getline(plain, line);
  EXPECT_EQ(line.find("time_offset"), std::string::npos) << line;
  // Not estimated: the offset stays at its prior, the error is the whole clock offset.
  EXPECT_DOUBLE_EQ(off.metrics["extrinsics"]["final_time_offset_s"].get<double>(), 0.0);
  const double t_end = off.metrics["sim_duration_s"].get<double>();
  EXPECT_GT(off.metrics["extrinsics"]["final_time_offset_err_s"].get<double>(),
            0.005 + 1e-4 * 0.9 * t_end);
  fs::remove_all(dir);
}

// The memory slope against a closed form: samples on known lines, some before the first lap.
TEST(RssGrowth, IsTheLeastSquaresSlopeAfterTheFirstLap) {
  std::vector<h::RssSample> rss;
  for (int i = 0; i <= 40; ++i) {
    const double d = 50.0 * i;  // m
    // Start-up (before 300 m) steep; then gross 2 + 7 MB/km, of it the record 7 MB/km.
    const double gross = d < 300 ? 10.0 + 0.5 * d : 150.0 + 2.0 * d / 1000.0 + 7.0 * d / 1000.0;
    const double noise = (i % 2 == 0 ? 0.01 : -0.01);
    rss.push_back({0.1 * i, d, gross + noise, gross - 40.0, 7.0 * d / 1000.0 + 1.0});
  }
  EXPECT_NEAR(h::rss_growth_mb_per_km(rss, 300.0, false), 9.0, 0.02);
  EXPECT_NEAR(h::rss_growth_mb_per_km(rss, 300.0, true), 2.0, 1e-9);
  EXPECT_GT(h::rss_growth_mb_per_km(rss, 0.0, false), 20.0);             // the start-up included
  EXPECT_TRUE(std::isnan(h::rss_growth_mb_per_km(rss, 1950.0, false)));  // 2 samples left
  EXPECT_TRUE(std::isnan(h::rss_growth_mb_per_km({}, 0.0, true)));
}

TEST_F(ShortRun, TheIdealWorldWritesNoRideData) {
  EXPECT_FALSE(fs::exists(*dir_ / "a/road.csv"));
  const h::Json m = h::Json::parse(read(*dir_ / "a/metrics.json"));
  EXPECT_FALSE(m.contains("ride"));
}

TEST(RoadRun, WritesWhatTheCarFeltAndRepeatsItself) {
  // A short class C run, twice: road.csv (the report's contract) and the ride figures, the
  // same numbers both times.
  const fs::path dir = fs::temp_directory_path() / ("limo_road_run_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const h::RunSetup setup = h::load_run_setup(
      kRepo / "scenarios/acceleration.yaml",
      std::vector<std::string>{"duration=3.5", "sensors.lidar.model=VLP-16", "criteria=[]",
                               "road.class=C", "car.drivetrain_vibration.enabled=true"});
  h::run_scenario(setup, dir / "a");
  h::run_scenario(setup, dir / "b");
  const std::string csv = read(dir / "a/road.csv");
  EXPECT_EQ(csv, read(dir / "b/road.csv"));
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header,
            "t,distance_m,speed_mps,road_fl_m,road_fr_m,road_rl_m,road_rr_m,susp_fl_m,susp_fr_m,"
            "susp_rl_m,susp_rr_m,wheels_on_ground,acc_z_mps2");
  int rows = 0;
  double t_prev = -1;
  while (std::getline(in, line)) {
    const double t = std::stod(line.substr(0, line.find(',')));
    if (rows >= 2) {
      EXPECT_NEAR(t - t_prev, 0.005, 1e-6);  // the 200 Hz truth rate (after the first row)
    }
    t_prev = t;
    ++rows;
  }
  EXPECT_GT(rows, 500);
  h::Json a = h::Json::parse(read(dir / "a/metrics.json"));
  h::Json b = h::Json::parse(read(dir / "b/metrics.json"));
  ASSERT_TRUE(a.contains("ride"));
  EXPECT_EQ(a["ride"], b["ride"]);
  a.erase("timing"), b.erase("timing");
  EXPECT_EQ(a, b);
  // Class C is a real roughness, cm scale under the wheels.
  const double road_std = a["ride"]["road_height_std_m"].get<double>();
  EXPECT_GT(road_std, 0.002);
  EXPECT_LT(road_std, 0.05);
  fs::remove_all(dir);
}

TEST(NoCriteria, ARunWithoutCriteriaIsNeitherPassNorFail) {
  // Nothing checked: metrics.json says "pass": null with "criteria": 0, run.log "ran (no
  // criteria)", never PASS.
  const fs::path dir =
      fs::temp_directory_path() / ("limo_no_criteria_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const h::RunSetup setup = h::load_run_setup(
      kRepo / "scenarios/acceleration.yaml",
      std::vector<std::string>{"duration=2.5", "sensors.lidar.model=VLP-16", "criteria=[]"});
  ASSERT_TRUE(setup.scenario.criteria.empty());
  const h::RunOutcome r = h::run_scenario(setup, dir);
  EXPECT_TRUE(r.failures.empty());
  const h::Json m = h::Json::parse(read(dir / "metrics.json"));
  EXPECT_TRUE(m["pass"].is_null()) << m["pass"];
  EXPECT_EQ(m["criteria"], 0);
  EXPECT_GT(m["distance_m"].get<double>(), 1.0) << "the run itself happened";
  const std::string log = read(dir / "run.log");
  EXPECT_NE(log.find("result: ran (no criteria)"), std::string::npos) << log;
  EXPECT_EQ(log.find("PASS"), std::string::npos) << log;
  fs::remove_all(dir);
}

/// A results folder of hand-written metrics.json files (folder name -> content).
fs::path results_folder(const std::string& tag, const std::map<std::string, h::Json>& runs) {
  const fs::path dir =
      fs::temp_directory_path() / ("limo_summary_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const auto& [folder, metrics] : runs) {
    fs::create_directories(dir / folder);
    std::ofstream(dir / folder / "metrics.json") << metrics.dump(2);
  }
  return dir;
}

h::Json summary_metrics(const std::string& scenario, std::uint64_t seed, const h::Json& pass) {
  h::Json m;
  m["scenario"] = scenario;
  m["seed"] = seed;
  m["sim_duration_s"] = 10.0;
  m["pass"] = pass;
  m["failures"] =
      pass == false ? h::Json::array({"error.ate_rmse_m = 1 > max 0.5"}) : h::Json::array();
  return m;
}

/// The table row (line) holding `needle`.
std::string row_with(const std::string& table, const std::string& needle) {
  std::istringstream in(table);
  for (std::string line; std::getline(in, line);) {
    if (line.find(needle) != std::string::npos) return line;
  }
  return {};
}

TEST(Summary, ARunWithoutCriteriaIsShownAndNotCountedAsPassed) {
  const fs::path dir = results_folder("verdicts", {{"a", summary_metrics("a", 1, true)},
                                                   {"b", summary_metrics("b", 1, false)},
                                                   {"c", summary_metrics("c", 1, nullptr)}});
  const std::string table = h::summarize_runs(dir);
  EXPECT_NE(row_with(table, "| a ").find("| pass |"), std::string::npos) << table;
  EXPECT_NE(row_with(table, "| b ").find("**FAIL**"), std::string::npos) << table;
  const std::string c = row_with(table, "| c ");
  EXPECT_NE(c.find("ran (no criteria)"), std::string::npos) << table;
  EXPECT_EQ(c.find("pass |"), std::string::npos) << table;
  EXPECT_NE(table.find("1 of 3 passed; 1 ran without criteria"), std::string::npos) << table;
  fs::remove_all(dir);
}

/// The true IMU poses of a car whose chassis frame (rear axle centre on the ground) is at
/// (x, y) with heading yaw, one per element: T_world_imu = T_world_chassis * T_chassis_imu.
limo::sim::metrics::Trajectory chassis_path(const std::vector<Eigen::Vector3d>& x_y_yaw,
                                            const limo::sim::world::CarParams& car) {
  limo::sim::metrics::Trajectory out;
  Eigen::Isometry3d T_chassis_imu = Eigen::Isometry3d::Identity();
  T_chassis_imu.translation() = car.imu_mount.xyz;  // level mount (rpy 0)
  for (std::size_t i = 0; i < x_y_yaw.size(); ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(x_y_yaw[i].z(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x_y_yaw[i].x(), x_y_yaw[i].y(), 0.0);
    out.push_back(0.005 * double(i), T * T_chassis_imu);
  }
  return out;
}

TEST(Summary, RepeatedRunsOfOneScenarioShowTheirFolderAndSeed) {
  // `limo run lap.yaml --seed N --out results/lap_sN` three times: the rows must differ.
  const fs::path dir =
      results_folder("seeds", {{"lap_nominal", summary_metrics("lap_nominal", 1, true)},
                               {"lap_s2", summary_metrics("lap_nominal", 2, true)},
                               {"lap_s3", summary_metrics("lap_nominal", 3, false)}});
  const std::string table = h::summarize_runs(dir);
  std::istringstream in(table);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("| scenario | seed | pass |", 0), 0u) << header;
  EXPECT_EQ(row_with(table, "| lap_nominal | 1 | pass |"), row_with(table, "| lap_nominal |"))
      << "the run named after its scenario shows no folder: " << table;
  EXPECT_NE(row_with(table, "| lap_nominal (lap_s2/) | 2 | pass |"), "") << table;
  EXPECT_NE(row_with(table, "| lap_nominal (lap_s3/) | 3 | **FAIL** |"), "") << table;
  fs::remove_all(dir);
}

TEST(ConeHits, CountsTheDistinctConesTheFootprintOverlapsByHand) {
  namespace w = limo::sim::world;
  const w::CarParams car;  // default geometry
  ASSERT_TRUE(car.imu_mount.rpy.isZero());
  // Seen from above the car reaches |y| <= 0.71 m beside its centre line: front tyres at
  // +-track_front / 2 = 0.61 m, 0.20 m wide (front wing 0.70 m, body 0.32 m). A cone at
  // lateral offset d is touched iff d - base / 2 < 0.71: small cones (0.228 m) iff
  // d < 0.824, big ones (0.285 m) iff d < 0.8525.
  w::Track track;
  track.cones = {{{10.0, 0.0}, w::ConeType::kBlue},        // in the path: hit
                 {{11.0, 0.6}, w::ConeType::kBlue},        // under the left tyres: hit
                 {{12.0, -0.75}, w::ConeType::kYellow},    // right tyres and wing: hit
                 {{13.0, 0.9}, w::ConeType::kBlue},        // 0.786 > 0.71: missed
                 {{14.0, -1.5}, w::ConeType::kYellow},     // missed
                 {{15.0, 0.83}, w::ConeType::kBigOrange},  // 0.6875 < 0.71: hit
                 {{16.0, 0.83}, w::ConeType::kBlue},       // 0.716 > 0.71: missed
                 {{40.0, 0.0}, w::ConeType::kBlue}};       // beyond the front wing's reach
  // Along +x from x = -5 to 25 (front wing at 27.05 m), 5 cm per 5 ms, then back along the
  // same line (heading -x): hit cones are counted once.
  std::vector<Eigen::Vector3d> path;
  for (int i = 0; i <= 600; ++i) path.emplace_back(-5.0 + 0.05 * i, 0.0, 0.0);
  EXPECT_EQ(limo::sim::harness::cone_hits(chassis_path(path, car), track, car), 4u);
  for (int i = 600; i >= 0; --i) path.emplace_back(-5.0 + 0.05 * i, 0.0, M_PI);
  EXPECT_EQ(limo::sim::harness::cone_hits(chassis_path(path, car), track, car), 4u);

  // Heading +y: the left side is -x. (-0.6, 10) is under the left tyres, (0.9, 12) missed.
  w::Track north;
  north.cones = {{{-0.6, 10.0}, w::ConeType::kBlue}, {{0.9, 12.0}, w::ConeType::kYellow}};
  path.clear();
  for (int i = 0; i <= 600; ++i) path.emplace_back(0.0, -5.0 + 0.05 * i, M_PI / 2);
  EXPECT_EQ(limo::sim::harness::cone_hits(chassis_path(path, car), north, car), 1u);

  // Turning in place by 90 deg about the rear axle, recorded only at its start and end: a
  // cone at 45 deg, 1.8 m out, is under the body half way through (at the end points the car
  // covers |y| <= 0.71 resp. |x| <= 0.71 only): found between the samples.
  w::Track side;
  side.cones = {{{1.8 * std::cos(M_PI / 4), 1.8 * std::sin(M_PI / 4)}, w::ConeType::kBlue}};
  EXPECT_EQ(limo::sim::harness::cone_hits(
                chassis_path({{0.0, 0.0, 0.0}, {0.0, 0.0, M_PI / 2}}, car), side, car),
            1u);
  EXPECT_EQ(limo::sim::harness::cone_hits(chassis_path({{0.0, 0.0, 0.0}}, car), side, car), 0u);
}

TEST(RegistrationMetric, ExactReturnsPlacedByAnOffsetTrajectoryAgainstTheClosedForm) {
  // Ground z = 0 and a wall x = 20 (its face at x = 19.9). The truth: the LiDAR (= IMU) at
  // (0, 0, 1), level. Exact returns: 40 on the ground, 40 on the wall.
  auto model = limo::sim::test::load_mjcf(R"(<mujoco><worldbody>
      <geom type="plane" size="60 60 1"/>
      <geom type="box" pos="20 0 2" size="0.1 15 2"/>
    </worldbody></mujoco>)");
  const limo::sim::sensors::EmbreeScene scene(model.get());
  h::RunRecord rec;
  rec.T_world_coreworld = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> ground, wall;
  for (int i = 0; i < 40; ++i) {
    ground.emplace_back(3.0 + 0.3 * i, -4.0 + 0.2 * i, -1.0);
    wall.emplace_back(19.9, -8.0 + 0.4 * i, -0.5 + 0.05 * i);
  }
  for (const auto* set : {&ground, &wall})
    for (const Eigen::Vector3d& p : *set) rec.returns.push_back({0.5, p.cast<float>()});
  rec.returns.push_back({2.0, Eigen::Vector3f(5, 0, -1)});      // after the estimate: left out
  rec.returns.push_back({0.5, Eigen::Vector3f(0.3, 0, -0.5)});  // nearer than min_range: out
  const auto estimate = [&](const Eigen::Vector3d& p, double yaw) {
    rec.estimates.clear();
    for (double t : {0.0, 1.0}) {
      limo::State x;
      x.t = t;
      x.p_world_imu = p;
      x.q_world_imu = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
      rec.estimates.push_back(x);
    }
  };
  // 5 cm too high: every ground return 5 cm off, the wall's unaffected.
  estimate(Eigen::Vector3d(0, 0, 1.05), 0.0);
  std::vector<double> d = h::registration_errors(rec, scene, 1.0, 100.0);
  ASSERT_EQ(d.size(), 80u);
  for (int i = 0; i < 40; ++i) {
    EXPECT_NEAR(d[i], 0.05, 1e-4) << "ground " << i;
    EXPECT_NEAR(d[40 + i], 0.0, 1e-4) << "wall " << i;
  }
  // Yawed by 0.2 deg: the ground is unaffected, a wall return at (19.9, y) lands
  // |19.9 (1 - cos a) + y sin a| from the face.
  const double a = 0.2 * M_PI / 180;
  estimate(Eigen::Vector3d(0, 0, 1), a);
  d = h::registration_errors(rec, scene, 1.0, 100.0);
  ASSERT_EQ(d.size(), 80u);
  for (int i = 0; i < 40; ++i) {
    EXPECT_NEAR(d[i], 0.0, 1e-4) << "ground " << i;
    const double y = wall[i].y();
    EXPECT_NEAR(d[40 + i], std::abs(19.9 * (1 - std::cos(a)) + y * std::sin(a)), 1e-4)
        << "wall " << i;
  }
}

TEST(RunFolder, AnEarlierRunsReportIsRemovedButOtherFilesStay) {
  const fs::path dir =
      fs::temp_directory_path() / ("limo_stale_report_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<std::string> stale = {"report.html",     "report.log",  "plots.log",
                                          "plot_errors.png", "chase_1.png", "top.png",
                                          "map.png",         "cones.png"};
  const std::vector<std::string> kept = {"notes.txt", "photo.png", "metrics.json"};
  for (const auto& n : stale) std::ofstream(dir / n) << "old";
  for (const auto& n : kept) std::ofstream(dir / n) << "mine";
  h::remove_stale_report(dir);
  for (const auto& n : stale) EXPECT_FALSE(fs::exists(dir / n)) << n;
  for (const auto& n : kept) EXPECT_TRUE(fs::exists(dir / n)) << n;
  fs::remove_all(dir);
}

TEST(Export, WritesOneScanPerRevolutionAndEveryImuSample) {
  const fs::path dir =
      fs::temp_directory_path() / ("limo_export_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const h::RunSetup setup =
      h::load_run_setup(kRepo / "scenarios/acceleration.yaml",
                        std::vector<std::string>{"duration=2.3", "sensors.lidar.model=VLP-16"});
  const h::ExportSummary s = h::export_scenario(setup, dir);
  // 2.0 s of sensors at 10 Hz: 20 revolutions (the last one flushed when the run ends).
  EXPECT_NEAR(double(s.sweeps), 20.0, 1.0);
  std::size_t files = 0, bytes = 0;
  for (const auto& e : fs::directory_iterator(dir / "velodyne")) {
    ++files;
    bytes += fs::file_size(e.path());
    EXPECT_EQ(fs::file_size(e.path()), fs::file_size(dir / "velodyne_t" / e.path().filename()));
  }
  EXPECT_EQ(files, s.sweeps);
  EXPECT_EQ(bytes, 16 * s.points);  // float32 x, y, z, reflectance
  std::ifstream imu(dir / "imu.csv");
  std::size_t lines = 0;
  for (std::string line; std::getline(imu, line);) ++lines;
  EXPECT_EQ(lines, s.imu_samples + 1);  // + header
  EXPECT_NEAR(double(s.imu_samples), 400.0 * 2.0, 2.0);
  fs::remove_all(dir);
}

TEST(Alignment, EstimateInARotatedFrameIsPlacedOnTheTruth) {
  // Truth: a quarter circle of radius 10 m at 1 m/s. The core's world is the truth rotated
  // by 30 deg about z and shifted; the estimate is exactly the truth in that frame.
  h::RunRecord r;
  Eigen::Isometry3d T_world_core = Eigen::Isometry3d::Identity();
  T_world_core.linear() = Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_world_core.translation() = Eigen::Vector3d(3, -2, 0.5);
  r.T_world_coreworld = T_world_core;
  for (int i = 0; i <= 150; ++i) {
    const double t = 0.1 * i, a = t / 10.0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(a + M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(10 * std::cos(a), 10 * std::sin(a), 0.3);
    r.truth.push_back({t, T, 1.0, 0.1});
    if (i % 2 == 0) {
      limo::State x;
      x.t = t;
      const Eigen::Isometry3d Tc = T_world_core.inverse() * T;
      x.q_world_imu = Eigen::Quaterniond(Tc.linear());
      x.p_world_imu = Tc.translation();
      r.estimates.push_back(x);
    }
  }
  const h::AlignedTrajectories tr = h::align_trajectories(r);
  ASSERT_EQ(tr.estimate.size(), 76u);
  for (std::size_t i = 0; i < tr.estimate.size(); ++i) {
    EXPECT_LT(
        (tr.estimate.poses[i].translation() - r.truth[2 * i].T_world_imu.translation()).norm(),
        1e-9);
    EXPECT_LT(
        (tr.truth_at_estimate.poses[i].translation() - r.truth[2 * i].T_world_imu.translation())
            .norm(),
        1e-9);
  }
}

}  // namespace
