// limo odometry LOG_DIR --out DIR [--config FILE] [--set core.key=value ...]
// Runs the core on a sensor log in `limo export`'s layout (recorded data in the same layout
// works too) and writes est.tum, map.ply, the map as a product (map_fused.ply, cones.csv,
// cones.yaml; in the core's frame as est.tum), metrics.json (timing, the final LiDAR-IMU time
// offset; with the log's gt.tum, the trajectory figures), timeseries.csv and run.log. Exit 0,
// or 2 on bad input.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "harness/config.hpp"
#include "harness/log_replay.hpp"
#include "verbs.hpp"

namespace limo::sim::app {
namespace {

namespace h = limo::sim::harness;

struct OdometryArgs {
  std::string log, out, config;
  std::vector<std::string> sets;
};

void run_odometry(const OdometryArgs& a) {
  h::ReplayOptions options;
  try {
    options.core = h::load_core_params(a.config, a.sets);
  } catch (const config::ConfigError& e) {
    std::cerr << "limo odometry: " << e.what() << "\n";
    throw CLI::RuntimeError(kExitBadInput);
  }
  try {
    const sensors::KittiReader log(a.log);
    const h::ReplayResult r = h::replay_log(log, options);
    const h::Json m = h::write_replay_folder(log, r, options.core, a.out);
    std::printf(
        "%s: %s on %zu sweeps, %.1f s: rel %.3f %%, max err %.3f m | core %.2f ms CPU per "
        "rotation, real-time factor %.1f -> %s\n",
        a.log.c_str(), options.core.preset.c_str(), log.sweeps(), r.log_duration_s,
        h::metric_at(m, "error.seed_relative_pct"), h::metric_at(m, "error.max_pos_err_m"),
        h::metric_at(m, "timing.cpu_ms_per_rotation"),
        h::metric_at(m, "timing.core_realtime_factor"), a.out.c_str());
  } catch (const std::exception& e) {
    std::cerr << "limo odometry: " << e.what() << "\n";
    throw CLI::RuntimeError(kExitBadInput);
  }
}

}  // namespace

void register_odometry(CLI::App& app) {
  auto args = std::make_shared<OdometryArgs>();
  CLI::App* cmd =
      app.add_subcommand("odometry", "run the core on a sensor log (limo export's layout)");
  cmd->add_option("log", args->log, "log folder (velodyne/, velodyne_t/, imu.csv, ...)")
      ->required();
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_option("--config", args->config, "YAML file with a core: section");
  cmd->add_option("--set", args->sets, "override a core key: core.key.path=value (repeatable)");
  cmd->callback([args] { run_odometry(*args); });
}

}  // namespace limo::sim::app
