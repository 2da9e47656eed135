#include "harness/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common/files.hpp"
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
  // Bad input is an error, as for `limo report`: no folder, or a folder without runs.
  if (!std::filesystem::is_directory(dir)) {
    throw std::runtime_error(
        dir.string() + (std::filesystem::exists(dir) ? ": not a folder" : ": no such folder"));
  }
  std::vector<std::filesystem::path> runs;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (std::filesystem::is_regular_file(entry.path() / "metrics.json"))
      runs.push_back(entry.path());
  }
  if (runs.empty()) {
    throw std::runtime_error(dir.string() +
                             ": no run folders in it (sub-folders with a metrics.json)");
  }
  std::sort(runs.begin(), runs.end());
  std::string out =
      "| scenario | seed | pass | sim s | dist m | peak m/s | peak deg/s | rel % | ATE m | "
      "max err m | max yaw ° | map p95 m | reg p95 m | fused p95 m | cones p95 m | cone recall | "
      "lat p95 m | RTF | failures |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  int passed = 0, known = 0, unjudged = 0;
  for (const auto& run : runs) {
    const auto path = run / "metrics.json";
    Json m;
    try {
      m = Json::parse(common::read_text(path));
    } catch (const std::exception& e) {
      throw std::runtime_error(path.string() + ": " + e.what());
    }
    // `pass` is true, false, or null: the scenario has no criteria (neither a pass nor a fail).
    const bool no_criteria = m.contains("pass") && m["pass"].is_null();
    const bool pass = m.contains("pass") && m["pass"].is_boolean() && m["pass"].get<bool>();
    passed += pass;
    unjudged += no_criteria;
    known += !pass && !no_criteria && m.contains("known_failure");
    // Repeated runs of one scenario differ by folder and seed: the folder is shown when it is
    // not the scenario's own name.
    const std::string folder = run.filename().string();
    const std::string scenario = m.contains("scenario") && m["scenario"].is_string()
                                     ? m["scenario"].get<std::string>()
                                     : folder;
    const std::string seed = m.contains("seed") ? m["seed"].dump() : "–";
    std::ostringstream row;
    row << "| " << scenario << (folder == scenario ? "" : " (" + folder + "/)") << " | " << seed
        << " | "
        << (pass                          ? "pass"
            : no_criteria                 ? "ran (no criteria)"
            : m.contains("known_failure") ? "**FAIL** (known)"
                                          : "**FAIL**");
    const std::pair<const char*, const char*> columns[] = {
        {"sim_duration_s", "%.1f"},
        {"distance_m", "%.0f"},
        {"gt.peak_speed_mps", "%.1f"},
        {"gt.peak_yaw_rate_dps", "%.0f"},
        {"error.seed_relative_pct", "%.3f"},
        {"error.ate_rmse_m", "%.3f"},
        {"error.max_pos_err_m", "%.3f"},
        {"error.max_yaw_err_deg", "%.2f"},
        {"map.p95_to_surface_m", "%.3f"},
        {"map.registration_p95_m", "%.3f"},
        {"map.fused_p95_to_surface_m", "%.3f"},
        {"cones.pos_err_p95_m", "%.3f"},
        {"cones.recall", "%.2f"},
        {"track_limits.lateral_err_p95_m", "%.3f"},
        {"timing.run_realtime_factor", "%.2f"}};
    for (const auto& [metric, format] : columns) row << " | " << fmt(metric_at(m, metric), format);
    row << " |";
    const char* sep = " ";
    for (const auto& f : m.value("failures", Json::array())) {
      row << sep << f.get<std::string>();
      sep = "; ";
    }
    row << " |\n";
    out += row.str();
  }
  std::ostringstream tail;
  tail << "\n" << passed << " of " << runs.size() << " passed";
  if (unjudged > 0) tail << "; " << unjudged << " ran without criteria (neither pass nor fail)";
  if (known > 0) tail << "; " << known << " known failures (see each scenario's known_failure)";
  tail << "\n";
  out += tail.str();
  return out;
}

}  // namespace limo::sim::harness
