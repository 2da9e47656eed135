#include "harness/log_replay.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/files.hpp"
#include "harness/config.hpp"
#include "harness/map_product.hpp"
#include "harness/run_folder.hpp"
#include "harness/scenario.hpp"
#include "limo/sim/metrics/statistics.hpp"
#include "limo/sim/metrics/trajectory_io.hpp"
#include "limo/so3.hpp"

namespace limo::sim::harness {

namespace {

namespace fs = std::filesystem;
namespace m = limo::sim::metrics;

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// What `limo odometry` reads of a YAML file: the core section, nothing else.
struct CoreConfig {
  limo::Params core;
};
void describe(config::Binder& b, CoreConfig& s) {
  b.field("core", s.core);
}

}  // namespace

limo::Params load_core_params(const fs::path& config_file,
                              const std::vector<std::string>& overrides) {
  CoreConfig c;
  if (!config_file.empty()) {
    if (!fs::is_regular_file(config_file)) {
      throw config::ConfigError(config_file.string(), 0, 0, "", "config file not found");
    }
    config::load_file(config_file, c);
  }
  config::apply_overrides(c, overrides);
  config::validate(c, config_file.empty() ? "--set" : config_file.string());
  return c.core;
}

ReplayResult replay_log(const sensors::KittiReader& log, const ReplayOptions& options) {
  limo::SensorSetup rig;
  if (options.sensors) {
    rig = *options.sensors;
  } else {
    rig.lidar_sweep_period = 1.0 / log.rotation_rate();
    rig.p_imu_lidar = log.T_imu_lidar().translation();
    rig.rotvec_imu_lidar = so3::log(log.T_imu_lidar().linear());
  }
  if (!(options.feed_step > 0)) throw std::invalid_argument("replay: feed_step must be > 0 s");
  limo::Odometry core(options.core, rig);
  ReplayResult out;
  const std::vector<limo::ImuSample>& imu = log.imu();
  std::size_t next_imu = 0, next_sweep = 0, next_point = 0;
  std::vector<limo::Point> sweep;
  const auto load_sweep = [&] {
    while (next_point >= sweep.size() && next_sweep < log.sweeps()) {
      sweep = log.sweep(next_sweep++);
      out.points += sweep.size();
      next_point = 0;
    }
  };
  load_sweep();
  const double t_first =
      std::min(imu.empty() ? INFINITY : imu.front().t, sweep.empty() ? INFINITY : sweep.front().t);
  double t_last = t_first;
  if (!std::isfinite(t_first)) throw std::runtime_error(log.dir().string() + ": an empty log");
  // Steps of feed_step on a grid from the first sample: its IMU samples, then its points.
  std::vector<limo::Point> chunk;
  for (std::int64_t k = 1;; ++k) {
    const double t_end = t_first + double(k) * options.feed_step;
    const bool imu_left = next_imu < imu.size();
    load_sweep();
    const bool points_left = next_point < sweep.size();
    if (!imu_left && !points_left) break;
    const double c0 = thread_cpu_s();
    const auto w0 = std::chrono::steady_clock::now();
    while (next_imu < imu.size() && imu[next_imu].t <= t_end) core.add(imu[next_imu++]);
    chunk.clear();
    while (true) {
      load_sweep();
      if (next_point >= sweep.size() || sweep[next_point].t > t_end) break;
      chunk.push_back(sweep[next_point++]);
    }
    if (!chunk.empty()) {
      core.add(chunk);
      t_last = std::max(t_last, chunk.back().t);
    }
    const std::uint64_t slices_before = core.diagnostics().slices;
    std::vector<limo::State> states = core.step();
    out.core_cpu_s += thread_cpu_s() - c0;
    out.core_wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    if (core.diagnostics().slices > slices_before) {
      out.slice_ms.push_back(core.diagnostics().last_slice_ms);
    }
    for (limo::State& x : states) {
      if (!out.states.empty() && x.t <= out.states.back().t) continue;
      out.states.push_back(std::move(x));
    }
    if (next_imu > 0) t_last = std::max(t_last, imu[next_imu - 1].t);
  }
  out.log_duration_s = t_last - t_first;
  out.map = core.map().points();
  out.fused = core.fused_map().points();
  out.diagnostics = core.diagnostics();
  out.counters = core.counters();
  return out;
}

Json write_replay_folder(const sensors::KittiReader& log, const ReplayResult& r,
                         const limo::Params& core, const fs::path& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir)) throw std::runtime_error(out_dir.string() + ": cannot create");
  m::Trajectory est;
  for (const limo::State& x : r.states) est.push_back(x.t, x.T_world_imu());
  m::write_tum((out_dir / "est.tum").string(), est);
  write_ply(out_dir / "map.ply", r.map);
  // The map as a product, in the core's frame as est.tum (no true cones in a log to score
  // them against): the fused map and the cones extracted from it, the start at the origin.
  const std::vector<limo::MappedCone> cones = limo::extract_cones(r.fused, core.cone_map);
  write_map_product(out_dir, r.fused, cones, world::Pose2d{});

  Json j;
  j["method"] = core.preset;
  j["log"] = fs::absolute(log.dir()).lexically_normal().string();
  j["sim_duration_s"] = r.log_duration_s;
  std::vector<std::string> notes;
  const fs::path gt_file = log.dir() / "gt.tum";
  if (fs::is_regular_file(gt_file)) {
    const m::Trajectory gt = m::read_tum(gt_file.string());
    const TrajectoryScore s = score_trajectory(gt, est);
    j["distance_m"] = json_number(gt.size() >= 2 ? gt.path_length() : NAN);
    j["error"] = s.error;
    notes = s.notes;
    write_timeseries(out_dir / "timeseries.csv", s.timeseries);
  } else {
    notes.push_back("no gt.tum in the log: no trajectory figures");
  }
  const double p50 = r.slice_ms.empty() ? NAN : m::percentile(r.slice_ms, 50.0);
  const double p99 = r.slice_ms.empty() ? NAN : m::percentile(r.slice_ms, 99.0);
  j["timing"] = {{"core_cpu_s", r.core_cpu_s},
                 {"core_wall_s", r.core_wall_s},
                 {"core_realtime_factor",
                  json_number(r.core_cpu_s > 0 ? r.log_duration_s / r.core_cpu_s : NAN)},
                 {"update_ms_p50", json_number(p50)},
                 {"update_ms_p99", json_number(p99)},
                 {"cpu_ms_per_rotation",
                  json_number(r.log_duration_s > 0
                                  ? 1e3 * r.core_cpu_s / (r.log_duration_s * log.rotation_rate())
                                  : NAN)}};
  j["map"] = {{"points", r.map.size()}, {"fused_points", r.fused.size()}};
  j["cones"] = {{"estimated", cones.size()}};
  // The LiDAR-IMU time offset the core ended with (its prior when not estimated), and its std.
  if (!r.states.empty()) {
    j["extrinsics"] = {
        {"final_time_offset_s", r.states.back().lidar_time_offset},
        {"final_time_offset_std_s", json_number(r.diagnostics.lidar_time_offset_std)}};
  }
  j["inputs"] = {{"lidar_points", r.points},
                 {"lidar_points_used", r.counters.points_accepted},
                 {"imu_samples", r.counters.imu_accepted}};
  j["core"] = {{"slices", r.diagnostics.slices},
               {"updates", r.diagnostics.updates},
               {"updates_skipped", r.diagnostics.updates_skipped},
               {"updates_degenerate", r.diagnostics.updates_degenerate},
               {"rotations_mapped", r.diagnostics.rotations_mapped}};
  j["notes"] = notes;
  common::write_text(out_dir / "metrics.json", j.dump(2) + "\n");
  std::string text = "log " + log.dir().string() + " (" + std::to_string(log.sweeps()) +
                     " sweeps, " + std::to_string(log.imu().size()) + " IMU samples)\n";
  text += "core preset " + core.preset + ": " + std::to_string(r.states.size()) + " states, " +
          std::to_string(r.diagnostics.updates) + " updates\n";
  for (const std::string& n : notes) text += "note: " + n + "\n";
  common::write_text(out_dir / "run.log", text);
  return j;
}

}  // namespace limo::sim::harness
