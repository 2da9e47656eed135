#include "harness/run_folder.hpp"

#include "harness/map_product.hpp"

#include <bit>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "common/files.hpp"

#include "limo/sim/metrics/trajectory_io.hpp"

namespace limo::sim::harness {
namespace {

using common::write_text;

namespace fs = std::filesystem;

std::ofstream open_out(const fs::path& path, std::ios::openmode mode = std::ios::out) {
  std::ofstream out(path, mode);
  if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
  return out;
}

void write_updates(const fs::path& path, const std::vector<SliceRecord>& slices) {
  std::ofstream out = open_out(path);
  out << "t,latency_ms,iterations,matches,degenerate_dirs,residual_m,points,"
         "corr_rx_deg,corr_ry_deg,corr_rz_deg,corr_x_m,corr_y_m,corr_z_m,"
         "vel_x_mps,vel_y_mps,vel_z_mps,bias_acc_x,bias_acc_y,bias_acc_z,bias_gyr_x,bias_gyr_y,"
         "bias_gyr_z\n";
  char line[512];
  for (const SliceRecord& s : slices) {
    constexpr double kDeg = 180.0 / 3.14159265358979323846;
    const Eigen::Matrix<double, 6, 1>& c = s.correction;
    const Eigen::Vector3d &v = s.velocity, &ba = s.bias_acc, &bg = s.bias_gyr;
    std::snprintf(line, sizeof line,
                  "%.5f,%.4f,%d,%d,%d,%.6f,%d,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.6f,"
                  "%.6f,%.6f,%.7f,%.7f,%.7f\n",
                  s.t, s.latency_ms, s.iterations, s.matches, s.degenerate_dirs, s.residual_m,
                  s.points, kDeg * c[0], kDeg * c[1], kDeg * c[2], c[3], c[4], c[5], v.x(), v.y(),
                  v.z(), ba.x(), ba.y(), ba.z(), bg.x(), bg.y(), bg.z());
    out << line;
  }
}

void write_road(const fs::path& path, const std::vector<RideSample>& ride) {
  std::ofstream out = open_out(path);
  out << "t,distance_m,speed_mps,road_fl_m,road_fr_m,road_rl_m,road_rr_m,susp_fl_m,susp_fr_m,"
         "susp_rl_m,susp_rr_m,wheels_on_ground,acc_z_mps2\n";
  char line[384];
  for (const RideSample& r : ride) {
    std::snprintf(
        line, sizeof line, "%.4f,%.3f,%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%d,%.5f\n", r.t,
        r.distance, r.speed, r.road_z[0], r.road_z[1], r.road_z[2], r.road_z[3], r.suspension[0],
        r.suspension[1], r.suspension[2], r.suspension[3], r.wheels_on_ground, r.acc_z);
    out << line;
  }
}

// The IMU samples the core got (scripts/report/README.md, imu.csv).
void write_imu(const fs::path& path, const std::vector<limo::ImuSample>& samples) {
  std::ofstream out = open_out(path);
  out << "t,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyr_x_radps,gyr_y_radps,gyr_z_radps\n";
  char line[256];
  for (const limo::ImuSample& s : samples) {
    std::snprintf(line, sizeof line, "%.9f,%.7e,%.7e,%.7e,%.7e,%.7e,%.7e\n", s.t, s.acc.x(),
                  s.acc.y(), s.acc.z(), s.gyr.x(), s.gyr.y(), s.gyr.z());
    out << line;
  }
}

}  // namespace

void write_timeseries(const fs::path& path, const std::vector<TimeseriesRow>& rows,
                      bool time_offset, bool rss) {
  std::ofstream out = open_out(path);
  out << "t,speed_mps,yaw_rate_dps,pos_err_m,yaw_err_deg,err_x_m,err_y_m,err_z_m,"
         "err_roll_deg,err_pitch_deg,lateral_err_m";
  out << (time_offset ? ",time_offset_est_s,time_offset_std_s,time_offset_true_s" : "");
  out << (rss ? ",rss_mb\n" : "\n");
  char line[512];
  for (const TimeseriesRow& r : rows) {
    std::snprintf(line, sizeof line, "%.4f,%.4f,%.3f,%.5f,%.4f,%.5f,%.5f,%.5f,%.4f,%.4f,%.5f", r.t,
                  r.speed_mps, r.yaw_rate_dps, r.pos_err_m, r.yaw_err_deg, r.err_x_m, r.err_y_m,
                  r.err_z_m, r.err_roll_deg, r.err_pitch_deg, r.lateral_err_m);
    out << line;
    if (time_offset) {
      std::snprintf(line, sizeof line, ",%.7f,%.7f,%.7f", r.time_offset_est_s, r.time_offset_std_s,
                    r.time_offset_true_s);
      out << line;
    }
    if (rss) {
      std::snprintf(line, sizeof line, ",%.1f", r.rss_mb);
      out << line;
    }
    out << '\n';
  }
}

void write_ply(const fs::path& path, const std::vector<Eigen::Vector3f>& points) {
  static_assert(std::endian::native == std::endian::little, "PLY writer assumes little endian");
  std::ofstream out = open_out(path, std::ios::out | std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\ncomment limo-velo-sim map, world frame, m\n"
      << "element vertex " << points.size() << "\nproperty float x\nproperty float y\n"
      << "property float z\nend_header\n";
  for (const Eigen::Vector3f& p : points) out.write(reinterpret_cast<const char*>(p.data()), 12);
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

void remove_stale_report(const fs::path& run_dir) {
  // A report of an earlier run in the same folder would otherwise describe the old run.
  for (const fs::directory_entry& e : fs::directory_iterator(run_dir)) {
    const std::string name = e.path().filename().string();
    const bool ours_png =
        e.path().extension() == ".png" &&
        (name.rfind("plot_", 0) == 0 || name.rfind("chase_", 0) == 0 || name == "top.png" ||
         name == "map.png" || name == "cones.png" || name == "cone_scan.png");
    if (ours_png || name == "report.html" || name == "report.log" || name == "plots.log") {
      fs::remove(e.path());
    }
  }
}

const char* verdict(const RunOutcome& outcome) {
  if (outcome.no_criteria) return "ran (no criteria)";
  return outcome.pass ? "PASS" : "FAIL";
}

RunOutcome run_scenario(const RunSetup& setup, const fs::path& out_dir,
                        const RunnerOptions& options) {
  const Scenario& spec = setup.scenario;
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir)) {
    throw std::runtime_error(out_dir.string() + ": cannot create the run folder");
  }
  remove_stale_report(out_dir);
  Runner runner(setup, options);
  RunRecord record = runner.run();

  // Score: trajectories in the world, every figure, the pass criteria.
  const AlignedTrajectories tr = align_trajectories(record);
  Scores scores =
      score_run(setup, record, tr, runner.scene(), runner.track(), runner.world().options().car);
  RunOutcome outcome;
  outcome.failures = check_criteria(spec.criteria, scores.metrics);
  if (record.aborted) outcome.failures.insert(outcome.failures.begin(), *record.aborted);
  if (!record.T_world_coreworld) outcome.failures.push_back("the core never initialised");
  // Without criteria nothing was checked: neither a pass nor a fail (an aborted run still fails).
  outcome.no_criteria = spec.criteria.empty() && outcome.failures.empty();
  outcome.pass = !outcome.no_criteria && outcome.failures.empty();
  outcome.metrics = std::move(scores.metrics);
  outcome.metrics["pass"] = outcome.no_criteria ? Json(nullptr) : Json(outcome.pass);
  outcome.metrics["criteria"] = spec.criteria.size();
  outcome.metrics["failures"] = outcome.failures;
  if (!spec.known_failure.empty()) outcome.metrics["known_failure"] = spec.known_failure;

  // Write the run folder.
  write_text(out_dir / "metrics.json", outcome.metrics.dump(2) + "\n");
  metrics::write_tum((out_dir / "gt.tum").string(), tr.truth);
  metrics::write_tum((out_dir / "est.tum").string(), tr.estimate);
  std::vector<Eigen::Vector3f> map_world;
  if (record.T_world_coreworld) {
    const Eigen::Isometry3f T = record.T_world_coreworld->cast<float>();
    map_world.reserve(record.map_points.size());
    for (const Eigen::Vector3f& p : record.map_points) map_world.push_back(T * p);
  }
  write_ply(out_dir / "map.ply", map_world);
  write_map_product(out_dir, scores.fused_world, scores.cones, runner.track().start);
  // The true cones beside them, in the same format (as gt.tum beside est.tum).
  write_cones_eufs_csv(out_dir / "cones_gt.csv", true_cones(runner.track()), runner.track().start);
  write_timeseries(out_dir / "timeseries.csv", scores.timeseries, scores.time_offset_estimated,
                   scores.rss);
  write_updates(out_dir / "updates.csv", record.slices);
  if (!record.ride.empty()) {
    write_road(out_dir / "road.csv", record.ride);
  } else {
    fs::remove(out_dir / "road.csv", ec);  // an earlier run's in the same folder
  }
  write_imu(out_dir / "imu.csv", record.imu_fed);
  write_text(out_dir / "scenario.yaml", dump_scenario(spec));
  std::string log;
  for (const std::string& line : record.log) log += line + "\n";
  log += std::string("result: ") + verdict(outcome) + "\n";
  for (const std::string& f : outcome.failures) log += "  failed: " + f + "\n";
  write_text(out_dir / "run.log", log);
  return outcome;
}

}  // namespace limo::sim::harness
