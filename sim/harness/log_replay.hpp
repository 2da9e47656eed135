// `limo odometry`: the core on a recorded sensor log in `limo export`'s layout (how to run it on
// recorded data), and the folder it writes: est.tum (the core's states in its own world
// frame: gravity-aligned, at the IMU's start), map.ply (same frame), metrics.json (the core's
// timing; with the log's gt.tum, the trajectory figures as `limo run` computes them),
// timeseries.csv, run.log.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "harness/run_metrics.hpp"
#include "limo/odometry.hpp"
#include "limo/sim/sensors/kitti_export.hpp"

namespace limo::sim::harness {

struct ReplayOptions {
  limo::Params core;  ///< the core's tunables (a preset and --set overrides)
  /// The rig; default: the log's calib.txt (extrinsic prior, sweep period).
  std::optional<limo::SensorSetup> sensors;
  /// s, the feed's step: IMU samples and points of each step, then Odometry::step(), as the
  /// live run feeds them after each 1 kHz physics step.
  double feed_step = 0.001;
};

struct ReplayResult {
  std::vector<limo::State> states;           ///< in time order, the core's world frame
  std::vector<Eigen::Vector3f> map;          ///< the final map, same frame
  std::vector<limo::FusedMap::Point> fused;  ///< the fused map (the product), same frame
  std::vector<double> slice_ms;              ///< processing time of each slice (wall clock)
  double core_cpu_s = 0.0;                   ///< s, CPU time of the core's calls (this thread)
  double core_wall_s = 0.0;                  ///< s, wall time of the core's calls
  double log_duration_s = 0.0;               ///< s, from the first to the last sample of the log
  std::uint64_t points = 0;                  ///< points read from the log
  limo::OdometryDiagnostics diagnostics;
  limo::InputCounters counters;
};

/// The core's parameters for a replay: a `core:` section of a YAML file (a scenario's core block
/// reads the same; empty path: the defaults), then `--set core.a.b=v` overrides (the keys of
/// `limo run --help-config` under core.). Throws config::ConfigError naming file and field.
limo::Params load_core_params(const std::filesystem::path& config_file,
                              const std::vector<std::string>& overrides);

/// Feeds the whole log to a core built from `options`. Throws std::runtime_error naming a
/// log file that cannot be read, std::invalid_argument on bad parameters.
ReplayResult replay_log(const sensors::KittiReader& log, const ReplayOptions& options);

/// The replay's folder (see the top of this file). Returns metrics.json's content.
Json write_replay_folder(const sensors::KittiReader& log, const ReplayResult& result,
                         const limo::Params& core, const std::filesystem::path& out_dir);

}  // namespace limo::sim::harness
