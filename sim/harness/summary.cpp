#include "harness/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "harness/run_metrics.hpp"

namespace limo::sim::harness {
namespace {

std::string fmt(double v, const char* format) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

std::string summarize_runs(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> runs;
  if (std::filesystem::is_directory(dir)) {
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (std::filesystem::is_regular_file(entry.path() / "metrics.json")) runs.push_back(entry.path());
    }
  }
  std::sort(runs.begin(), runs.end());
  std::string out =
      "| scenario | pass | sim s | dist m | peak m/s | peak deg/s | rel % | ATE m | max err m | "
      "max yaw ° | map p95 m | lat p95 m | RTF | failures |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  int passed = 0;
  for (const auto& run : runs) {
    const auto path = run / "metrics.json";
    std::ifstream in(path);
    Json m;
    try {
      m = Json::parse(in);
    } catch (const std::exception& e) {
      throw std::runtime_error(path.string() + ": " + e.what());
    }
    const bool pass = m.value("pass", false);
    passed += pass;
    std::string failures;
    for (const auto& f : m.value("failures", Json::array())) {
      failures += (failures.empty() ? "" : "; ") + f.get<std::string>();
    }
    out += "| " + m.value("scenario", run.filename().string()) + " | " +
           (pass ? "pass" : "**FAIL**") + " | " + fmt(metric_at(m, "sim_duration_s"), "%.1f") +
           " | " + fmt(metric_at(m, "distance_m"), "%.0f") + " | " +
           fmt(metric_at(m, "gt.peak_speed_mps"), "%.1f") + " | " +
           fmt(metric_at(m, "gt.peak_yaw_rate_dps"), "%.0f") + " | " +
           fmt(metric_at(m, "error.seed_relative_pct"), "%.3f") + " | " +
           fmt(metric_at(m, "error.ate_rmse_m"), "%.3f") + " | " +
           fmt(metric_at(m, "error.max_pos_err_m"), "%.3f") + " | " +
           fmt(metric_at(m, "error.max_yaw_err_deg"), "%.2f") + " | " +
           fmt(metric_at(m, "map.p95_to_surface_m"), "%.3f") + " | " +
           fmt(metric_at(m, "track_limits.lateral_err_p95_m"), "%.3f") + " | " +
           fmt(metric_at(m, "timing.run_realtime_factor"), "%.2f") + " | " + failures + " |\n";
  }
  out += "\n" + std::to_string(passed) + " of " + std::to_string(runs.size()) + " passed\n";
  return out;
}

}  // namespace limo::sim::harness
