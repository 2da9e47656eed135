#include "harness/compare.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/files.hpp"
#include "common/json_path.hpp"
#include "common/process.hpp"
#include "common/scripts.hpp"
#include "harness/compare_internal.hpp"
#include "harness/config.hpp"
#include "harness/run_folder.hpp"
#include "harness/run_metrics.hpp"
#include "harness/scenario.hpp"
#include "limo/presets.hpp"
#include "limo/sim/metrics/trajectory_io.hpp"
#include "limo/sim/sensors/kitti_export.hpp"

namespace limo::sim::compare {

using detail::replace_all;
using detail::sweep_of;

using config::Binder;
using config::Check;
using config::Range;

void describe(Binder& b, MethodSpec& m) {
  b.field("name", m.name,
          Check{[](const std::string& n) {
                  return !n.empty() && n.find_first_of("/\\ {}") == std::string::npos;
                },
                "must be a non-empty folder name (no spaces, slashes or braces)"},
          "column and folder name");
  b.field("preset", m.preset, "a core preset (limo, fastlio2): the run is limo run");
  b.field("command", m.command, "an outside command reading {log}, writing {out}/est.tum");
  b.field("set", m.set, "key.path=value overrides of this method's runs (preset methods)");
  b.require(m.preset.empty() != m.command.empty(), "give exactly one of preset, command");
  b.require(m.command.empty() || m.set.empty(), "set applies to preset methods only");
  b.require(m.command.empty() || (m.command.find("{log}") != std::string::npos &&
                                  m.command.find("{out}") != std::string::npos),
            "a command names the log folder {log} and the output folder {out}");
}

void describe(Binder& b, CompareSpec& s) {
  b.field("name", s.name, "output folder name (results/compare/<name>)");
  b.field("description", s.description, "one line for comparison.md");
  b.field("thesis", s.thesis, "what the thesis reports, for comparison");
  b.field("scenarios", s.scenarios, "scenario files or globs, relative to this file");
  b.field("sweep", s.sweep, "or a sweep file: its points are the cases");
  b.field("seeds", s.seeds, "seeds of every case");
  b.field("seed_count", s.seed_count, Range{1, 1000}, "seeds 1..seed_count");
  b.field("set", s.set, "key.path=value overrides of every run");
  b.field("methods", s.methods, "presets of the core or outside commands");
  b.field("reference", s.reference, "the method compared (default: the first)");
  b.field("baseline", s.baseline, "the method it is compared with (default: the second)");
  b.field("metric", s.metric, "the tables' error, a metrics.json path (lower is better)");
  b.field("columns", s.columns, "more metrics.json paths for comparison.csv and .md");
  b.require(s.scenarios.empty() != s.sweep.empty(), "give exactly one of scenarios, sweep");
  b.require(s.sweep.empty() || (s.seeds.empty() && !s.seed_count),
            "a sweep's cases carry the sweep's own seeds (no seeds or seed_count here)");
}

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

/// An error found after loading, at the field's line when the file spells it.
[[noreturn]] void fail(const CompareSpec& spec, const std::string& field, const std::string& what) {
  throw config::ConfigError(spec.source.string(), config::line_of(spec.source, field).value_or(0),
                            0, field, what);
}

/// A top-level `in_suite: false` line: a benchmark-only scenario (the suite's CMake rule).
bool benchmark_only(const fs::path& file) {
  static const std::regex line(R"((^|\n)in_suite: *false)");
  const std::optional<std::string> text = common::try_read_text(file);
  return text && std::regex_search(*text, line);
}

/// The scenario files an entry names: a path, or a glob in its last part ("../*.yaml"). A glob
/// leaves out the benchmark-only scenarios (`in_suite: false`), as the ctest suite does; a path
/// names any.
std::vector<fs::path> expand_entry(const fs::path& base, const std::string& entry) {
  const fs::path p = (base / entry).lexically_normal();
  const std::string name = p.filename().string();
  if (name.find_first_of("*?[") == std::string::npos) return {p};
  std::vector<fs::path> out;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(p.parent_path(), ec)) {
    if (e.is_regular_file() && fnmatch(name.c_str(), e.path().filename().c_str(), 0) == 0 &&
        !benchmark_only(e.path())) {
      out.push_back(e.path());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::uint64_t> seeds_of(const CompareSpec& spec) {
  if (!spec.seeds.empty()) return spec.seeds;
  std::vector<std::uint64_t> s;
  for (int i = 1; i <= spec.seed_count.value_or(1); ++i) s.push_back(std::uint64_t(i));
  return s;
}

const MethodSpec* method_named(const CompareSpec& spec, const std::string& name) {
  for (const MethodSpec& m : spec.methods) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

/// The overrides of a preset method's run of a case.
std::vector<std::string> method_overrides(const MethodSpec& m, const Case& c) {
  std::vector<std::string> o = {"core.preset=" + m.preset};
  o.insert(o.end(), c.overrides.begin(), c.overrides.end());
  o.insert(o.end(), m.set.begin(), m.set.end());
  return o;
}

fs::path log_dir(const fs::path& out, const Case& c, const RunOptions& options,
                 const MethodSpec& m) {
  return out / "logs" / (options.only.empty() ? c.id : c.id + "." + m.name);
}

bool has_metrics(const fs::path& dir) {
  const std::optional<std::string> text = common::try_read_text(dir / "metrics.json");
  if (!text) return false;
  const Json j = Json::parse(*text, nullptr, false);
  return !j.is_discarded() && j.is_object() && j.contains("pass");
}

/// Single-quoted for /bin/sh.
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  q += replace_all(s, "'", "'\\''");
  q += '\'';
  return q;
}

/// A command method's output turned into a run folder like limo run's: its trajectory scored
/// against the log's ground truth (metrics.json with "pass": null, since a method has no
/// criteria; the wall time of the command), the error time series.
void score_command_run(const MethodSpec& m, const Case& c, const fs::path& log, const fs::path& dir,
                       const common::JobResult& job) {
  Json j;
  j["scenario"] = c.scenario.stem().string();
  j["seed"] = c.seed;
  j["method"] = m.name;
  j["command"] = m.command;
  std::vector<std::string> failures;
  metrics::Trajectory est;
  if (job.exit_code != 0) {
    failures.push_back("the command exited " + std::to_string(job.exit_code) +
                       " (see its compare_run.log)");
  }
  try {
    if (fs::is_regular_file(dir / "est.tum")) {
      est = metrics::read_tum((dir / "est.tum").string());
    } else if (fs::is_regular_file(dir / "est_lidar.tum")) {
      const metrics::Trajectory lidar = metrics::read_tum((dir / "est_lidar.tum").string());
      const Eigen::Isometry3d T_lidar_imu = sensors::KittiReader(log).T_imu_lidar().inverse();
      for (std::size_t i = 0; i < lidar.size(); ++i) {
        est.push_back(lidar.stamps[i], lidar.poses[i] * T_lidar_imu);
      }
    } else {
      failures.push_back("the command wrote no trajectory ({out}/est.tum or est_lidar.tum)");
    }
  } catch (const std::exception& e) {
    failures.push_back(std::string("its trajectory cannot be read: ") + e.what());
  }
  const metrics::Trajectory gt = metrics::read_tum((log / "gt.tum").string());
  const harness::TrajectoryScore s = harness::score_trajectory(gt, est);
  if (!est.empty() && est.size() < 3) failures.push_back("fewer than 3 poses: nothing to score");
  j["sim_duration_s"] = gt.size() >= 2 ? gt.stamps.back() - gt.stamps.front() : 0.0;
  j["distance_m"] = gt.path_length();
  j["error"] = s.error;
  const double span = j["sim_duration_s"].get<double>();
  j["timing"] = {{"run_wall_s", job.wall_s},
                 {"run_realtime_factor", job.wall_s > 0 ? Json(span / job.wall_s) : Json()}};
  j["notes"] = s.notes;
  j["pass"] = nullptr;
  j["failures"] = failures;
  common::write_text(dir / "metrics.json", j.dump(2) + "\n");
  if (!s.timeseries.empty()) harness::write_timeseries(dir / "timeseries.csv", s.timeseries);
  if (!s.estimate_in_world.empty()) {
    metrics::write_tum((dir / "est_world.tum").string(), s.estimate_in_world);
  }
}

}  // namespace

namespace detail {

std::optional<sweep::SweepSpec> sweep_of(const CompareSpec& spec) {
  if (spec.sweep.empty()) return std::nullopt;
  sweep::SweepSpec s = sweep::load_sweep(spec.sweep);
  s.set.insert(s.set.end(), spec.set.begin(), spec.set.end());
  return s;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t i = s.find(from); i != std::string::npos; i = s.find(from, i + to.size())) {
    s.replace(i, from.size(), to);
  }
  return s;
}

}  // namespace detail

MethodSpec parse_method(const std::string& text) {
  const auto bad = [&](const std::string& what) {
    throw config::ConfigError("--method", 0, 0, "", "'" + text + "': " + what);
  };
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) bad("expected NAME=preset:P or NAME='COMMAND'");
  MethodSpec m;
  m.name = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  if (value.starts_with("preset:")) {
    m.preset = value.substr(7);
    if (m.preset.empty()) bad("no preset after 'preset:'");
  } else {
    m.command = value;
  }
  // The file's own checks (a folder name, a command naming {log} and {out}).
  try {
    config::validate(m, "--method " + text);
  } catch (const config::ConfigError& e) {
    bad(e.detail());
  }
  return m;
}

CompareSpec load_compare(const fs::path& file, const std::vector<std::string>& overrides,
                         const std::vector<MethodSpec>& methods) {
  if (!fs::is_regular_file(file)) {
    throw config::ConfigError(file.string(), 0, 0, "",
                              fs::is_directory(file) ? "is a directory, not a comparison file"
                                                     : "comparison file not found");
  }
  CompareSpec spec;
  config::load_file(file, spec);
  config::apply_overrides(spec, overrides);
  config::validate(spec, file.string());
  spec.source = file;
  spec.methods.insert(spec.methods.end(), methods.begin(), methods.end());
  if (spec.methods.empty()) fail(spec, "methods", "no method: give methods: or --method");
  const fs::path base = fs::absolute(file).parent_path();
  if (!spec.sweep.empty() && !fs::is_regular_file(spec.sweep)) {
    fail(spec, "sweep", spec.sweep.string() + ": file not found");
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < spec.methods.size(); ++i) {
    const MethodSpec& m = spec.methods[i];
    const std::string field = "methods." + std::to_string(i);
    if (!names.insert(m.name).second) fail(spec, field + ".name", "'" + m.name + "' twice");
    if (!m.preset.empty()) {
      try {
        limo::preset_params(m.preset);
      } catch (const std::invalid_argument& e) {
        fail(spec, field + ".preset", e.what());
      }
    }
  }
  if (spec.reference.empty()) spec.reference = spec.methods.front().name;
  if (spec.baseline.empty() && spec.methods.size() > 1) spec.baseline = spec.methods[1].name;
  if (!method_named(spec, spec.reference)) fail(spec, "reference", "names no method");
  if (!spec.baseline.empty() && !method_named(spec, spec.baseline)) {
    fail(spec, "baseline", "names no method");
  }
  if (spec.baseline == spec.reference) fail(spec, "baseline", "is the reference itself");
  for (const std::string& metric : [&] {
         std::vector<std::string> all = spec.columns;
         all.push_back(spec.metric);
         return all;
       }()) {
    const auto known = harness::known_metrics();
    if (std::find(known.begin(), known.end(), metric) == known.end()) {
      fail(spec, "metric", "'" + metric + "' is not a numeric metrics.json field");
    }
  }
  for (const std::string& entry : spec.scenarios) {
    if (expand_entry(base, entry).empty()) fail(spec, "scenarios", "'" + entry + "' names no file");
  }
  // Every case loads with every method's overrides: bad input is found before anything runs.
  for (const Case& c : cases_of(spec)) {
    for (const MethodSpec& m : spec.methods) {
      try {
        harness::load_run_setup(c.scenario, m.preset.empty() ? c.overrides : method_overrides(m, c),
                                c.seed);
      } catch (const config::ConfigError& e) {
        fail(spec, "methods", "method " + m.name + " on " + c.id + ": " + e.what());
      }
    }
  }
  return spec;
}

std::vector<Case> cases_of(const CompareSpec& spec) {
  std::vector<Case> out;
  if (const std::optional<sweep::SweepSpec> sw = sweep_of(spec)) {
    for (const sweep::SweepPoint& p : sweep::expand(*sw)) {
      out.push_back({p.id, fs::absolute(sw->scenario).lexically_normal(), p.seed, p.overrides, p});
    }
    return out;
  }
  const fs::path base = fs::absolute(spec.source).parent_path();
  for (const std::string& entry : spec.scenarios) {
    for (const fs::path& file : expand_entry(base, entry)) {
      for (const std::uint64_t seed : seeds_of(spec)) {
        out.push_back({file.stem().string() + "_s" + std::to_string(seed), file, seed, spec.set,
                       std::nullopt});
      }
    }
  }
  return out;
}

std::string task_id(const MethodSpec& method, const Case& c) {
  return method.name + "/runs/" + c.id;
}

fs::path case_dir(const fs::path& out, const MethodSpec& method, const Case& c) {
  return out / "runs" / task_id(method, c);
}

RunSummary run(const CompareSpec& spec, const fs::path& out, const RunOptions& options) {
  if (options.limo_exe.empty() || !fs::exists(options.limo_exe)) {
    throw std::runtime_error("limo program not found: " + options.limo_exe.string());
  }
  const int jobs =
      options.jobs > 0 ? options.jobs : int(std::max(1u, std::thread::hardware_concurrency()));
  const std::vector<Case> cases = cases_of(spec);
  const std::string limo = options.limo_exe.string();
  RunSummary summary;
  summary.runs = cases.size() * spec.methods.size();

  // Phase 1: the preset methods' runs and the logs the command methods need.
  std::vector<common::Job> first;
  std::vector<std::string> labels;
  const bool any_command = std::any_of(spec.methods.begin(), spec.methods.end(),
                                       [](const MethodSpec& m) { return !m.command.empty(); });
  const auto selected = [&](const MethodSpec& m, const Case& c) {
    return options.only.empty() || options.only == task_id(m, c);
  };
  if (!options.only.empty() && std::none_of(cases.begin(), cases.end(), [&](const Case& c) {
        return std::any_of(spec.methods.begin(), spec.methods.end(),
                           [&](const MethodSpec& m) { return selected(m, c); });
      })) {
    throw std::runtime_error("no method and case '" + options.only + "' in this comparison");
  }
  for (const Case& c : cases) {
    for (const MethodSpec& m : spec.methods) {
      const fs::path dir = case_dir(out, m, c);
      if (m.preset.empty() || !selected(m, c) || has_metrics(dir)) continue;
      fs::create_directories(dir);
      common::Job job;
      job.argv = {limo,         "run",    c.scenario.string(),    "--out",
                  dir.string(), "--seed", std::to_string(c.seed), "--quiet"};
      for (const std::string& o : method_overrides(m, c)) {
        job.argv.push_back("--set");
        job.argv.push_back(o);
      }
      job.options.log = dir / "compare_run.log";
      first.push_back(job);
      labels.push_back(m.name + " " + c.id);
    }
    // The sensor log of the case (one per command method in a single task's run).
    const MethodSpec* user = nullptr;
    for (const MethodSpec& m : spec.methods) {
      if (!m.command.empty() && selected(m, c) && !has_metrics(case_dir(out, m, c))) user = &m;
    }
    if (!user) continue;
    const fs::path log = log_dir(out, c, options, *user);
    if (!fs::is_regular_file(log / "gt.tum")) {
      fs::create_directories(log);
      common::Job job;
      job.argv = {limo,         "export", c.scenario.string(),   "--out",
                  log.string(), "--seed", std::to_string(c.seed)};
      for (const std::string& o : c.overrides) {
        job.argv.push_back("--set");
        job.argv.push_back(o);
      }
      job.options.log = log.string() + ".log";
      first.push_back(job);
      labels.push_back("log " + c.id);
      ++summary.logs;
    }
  }
  std::size_t done = 0;
  const auto report = [&](const std::vector<std::string>& what, std::size_t total) {
    return [&, total](std::size_t i, const common::JobResult& r) {
      ++done;
      if (options.progress) {
        std::fprintf(stderr, "compare %s: %zu/%zu %s (exit %d, %.0f s)\n", spec.name.c_str(), done,
                     total, what[i].c_str(), r.exit_code, r.wall_s);
      }
    };
  };
  common::run_jobs(first, jobs, report(labels, first.size()));

  // Phase 2: the outside commands, on the logs; then their scores.
  std::vector<common::Job> second;
  std::vector<std::pair<const MethodSpec*, const Case*>> who;
  labels.clear();
  for (const Case& c : cases) {
    for (const MethodSpec& m : spec.methods) {
      const fs::path dir = case_dir(out, m, c);
      if (m.command.empty() || !selected(m, c) || has_metrics(dir)) continue;
      fs::create_directories(dir);
      const std::string cmd = replace_all(
          replace_all(m.command, "{log}", shell_quote(log_dir(out, c, options, m).string())),
          "{out}", shell_quote(dir.string()));
      common::Job job;
      job.argv = {"/bin/sh", "-c", cmd};
      job.options.log = dir / "compare_run.log";
      job.options.working_dir = fs::absolute(spec.source).parent_path();
      second.push_back(job);
      who.emplace_back(&m, &c);
      labels.push_back(m.name + " " + c.id);
    }
  }
  done = 0;
  const std::vector<common::JobResult> results =
      common::run_jobs(second, jobs, report(labels, second.size()));
  for (std::size_t i = 0; i < second.size(); ++i) {
    const auto [m, c] = who[i];
    score_command_run(*m, *c, log_dir(out, *c, options, *m), case_dir(out, *m, *c), results[i]);
  }
  if (!options.keep_logs && any_command) {
    if (options.only.empty()) {
      fs::remove_all(out / "logs");
    } else {
      for (const auto& [m, c] : who) {
        const fs::path log = log_dir(out, *c, options, *m);
        fs::remove_all(log);
        fs::remove(log.string() + ".log");
      }
      std::error_code ec;
      fs::remove(out / "logs", ec);  // once empty: the last task of the array
    }
  }
  summary.ran = first.size() - summary.logs + second.size();
  for (const Case& c : cases) {
    for (const MethodSpec& m : spec.methods)
      summary.without_metrics += selected(m, c) && !has_metrics(case_dir(out, m, c));
  }
  return summary;
}

}  // namespace limo::sim::compare
