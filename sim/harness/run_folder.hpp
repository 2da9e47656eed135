// A whole run: the Runner, the scoring, the pass criteria and the run folder
// (DESIGN.md "Command line and results"):
//   metrics.json   every figure, pass (true/false; null when the scenario has no criteria),
//                  criteria (how many were checked), failures
//   gt.tum est.tum TUM trajectories of the IMU frame in the world (estimate origin-aligned)
//   map.ply        the core's final map in the world, binary little-endian PLY
//   run.log        what happened
//   scenario.yaml  the resolved scenario (every field; reruns it exactly)
//   timeseries.csv, updates.csv   the report's time series (scripts/report/runio.py)
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "harness/run_metrics.hpp"
#include "harness/runner.hpp"
#include "harness/scenario.hpp"

namespace limo::sim::harness {

struct RunOutcome {
  Json metrics;       ///< as written to metrics.json
  bool pass = false;  ///< there were criteria, every one held, and the run was not aborted
  /// The scenario has no criteria and nothing failed: the run is neither a pass nor a fail
  /// ("ran (no criteria)", exit 0, `"pass": null` in metrics.json).
  bool no_criteria = false;
  std::vector<std::string> failures;  ///< one line per failed criterion
};

/// "PASS", "FAIL" or "ran (no criteria)".
const char* verdict(const RunOutcome& outcome);

/// Runs, scores and writes the run folder (created if needed). Throws on bad input
/// (before anything runs) and std::runtime_error naming a file that cannot be written.
RunOutcome run_scenario(const RunSetup& setup, const std::filesystem::path& out_dir,
                        const RunnerOptions& options = {});

/// Removes the report files (report.html, its PNGs and logs) of an earlier run in run_dir.
void remove_stale_report(const std::filesystem::path& run_dir);
/// timeseries.csv (scripts/report/README.md's columns); with `time_offset`, the columns of the
/// core's LiDAR-IMU time offset estimate follow; with `rss`, the process' resident set (MB).
void write_timeseries(const std::filesystem::path& path, const std::vector<TimeseriesRow>& rows,
                      bool time_offset = false, bool rss = false);
/// Binary little-endian PLY with float x, y, z.
void write_ply(const std::filesystem::path& path, const std::vector<Eigen::Vector3f>& points);

}  // namespace limo::sim::harness
