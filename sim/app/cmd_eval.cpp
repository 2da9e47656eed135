// limo eval --gt FILE --est FILE [--format tum|kitti] [--align none|se3|sim3|origin] ...
// Prints the trajectory metrics (the `error` block of metrics.json, plus evo-style detail).
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/json_path.hpp"
#include "limo/sim/metrics/evaluation.hpp"
#include "limo/sim/metrics/trajectory_io.hpp"
#include "verbs.hpp"

namespace limo::sim::app {
namespace {

namespace m = limo::sim::metrics;
using Json = nlohmann::ordered_json;
using common::json_number;

struct EvalOptions {
  std::string gt_path, est_path;
  std::string format = "tum";
  std::string gt_times, est_times;  // KITTI: times files, else a fixed rate
  double kitti_rate_hz = 10.0;
  std::string align = "se3";
  double max_diff_s = 0.01;
  double offset_s = 0.0;
  std::vector<int> deltas;
};

Json stats_json(const m::ErrorStats& s) {
  return Json{{"rmse", json_number(s.rmse)},
              {"mean", json_number(s.mean)},
              {"median", json_number(s.median)},
              {"std", json_number(s.std)},
              {"min", json_number(s.min)},
              {"max", json_number(s.max)},
              {"count", s.count}};
}

/// A trajectory file as read, with what the reader left out.
struct Loaded {
  m::Trajectory traj;
  m::TrajectoryReadReport report;
};

Loaded load(const EvalOptions& o, const std::string& path, const std::string& times) {
  Loaded l;
  if (o.format == "tum") {
    l.traj = m::read_tum(path, {}, &l.report);
  } else if (!times.empty()) {
    l.traj = m::read_kitti(path, times, {}, &l.report);
  } else {
    l.traj = m::read_kitti(path, o.kitti_rate_hz);
  }
  if (l.report.repeated_stamps > 0) {
    std::cerr << "limo eval: " << path << ": " << l.report.repeated_stamps
              << " pose(s) with a repeated timestamp left out, the first pose of each stamp kept"
              << " (first at line " << l.report.first_repeat_line << ")\n";
  }
  return l;
}

std::string span(const m::Trajectory& t) {
  std::ostringstream os;
  os << std::setprecision(15) << t.size() << " poses, t = " << t.stamps.front() << " .. "
     << t.stamps.back() << " s";
  return os.str();
}

/// The pair cannot be scored as asked: what is wrong with which files, and what to do.
void check_pair(const EvalOptions& o, const m::EvaluationConfig& config, const Loaded& gt,
                const Loaded& est) {
  const std::string files = "--gt " + o.gt_path + " and --est " + o.est_path;
  if (o.format == "kitti" && (o.gt_times.empty() || o.est_times.empty()) &&
      gt.traj.size() != est.traj.size()) {
    throw std::invalid_argument(
        o.gt_path + " has " + std::to_string(gt.traj.size()) + " poses, " + o.est_path + " " +
        std::to_string(est.traj.size()) +
        ": without times files KITTI poses are stamped at --rate and paired by index, which "
        "would match only the first ones; give both --gt-times and --est-times, or files "
        "with the same number of poses");
  }
  std::ostringstream window;
  window << "--max-diff " << o.max_diff_s << " s, --offset " << o.offset_s << " s";
  m::Association a;
  try {
    a = m::associate(gt.traj, est.traj, config.association);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument(
        "no matching timestamps between " + files + " (" + window.str() + "): ground truth " +
        span(gt.traj) + ", estimate " + span(est.traj) +
        "; both must use the same clock: shift the estimate with --offset or widen --max-diff");
  }
  const bool fitted =
      config.alignment == m::Alignment::kSE3 || config.alignment == m::Alignment::kSim3;
  if (fitted && a.pairs.size() < 3) {
    throw std::invalid_argument(
        "only " + std::to_string(a.pairs.size()) + " pose(s) of " + files + " match (" +
        window.str() + "): --align " + o.align +
        " fits a rigid transform and needs at least 3; use --align origin or none, widen "
        "--max-diff, or give longer trajectories");
  }
}

Json to_json(const m::Evaluation& r, const EvalOptions& o, const Loaded& gt, const Loaded& est) {
  Json j;
  j["gt_poses"] = r.gt_poses;
  j["est_poses"] = r.est_poses;
  j["gt_repeated_stamps"] = gt.report.repeated_stamps;
  j["est_repeated_stamps"] = est.report.repeated_stamps;
  j["matched_poses"] = r.matched_poses;
  j["duration_s"] = r.duration_s;
  j["distance_m"] = r.gt_length_m;
  j["alignment"] = o.align;
  j["alignment_scale"] = r.alignment.scale;
  j["ate_rmse_m"] = json_number(r.ate.trans.rmse);
  j["ate_mean_m"] = json_number(r.ate.trans.mean);
  j["ate_max_m"] = json_number(r.ate.trans.max);
  j["ate_rot_rmse_deg"] = json_number(r.ate.rot.rmse);
  j["ate_unaligned_rmse_m"] = json_number(r.ate_unaligned.trans.rmse);
  j["rpe_1s_trans_m"] = json_number(r.rpe_time.trans.rmse);
  j["rpe_1s_rot_deg"] = json_number(r.rpe_time.rot.rmse);
  j["rpe_1s_pairs"] = r.rpe_time.trans.count;
  j["seed_relative_pct"] = json_number(r.incremental.relative_pct);
  j["kitti_short_trans_pct"] = json_number(r.kitti_short.trans_pct);
  j["kitti_short_rot_deg_per_m"] = json_number(r.kitti_short.rot_deg_per_m);
  j["kitti_short_segments"] = r.kitti_short.segments;
  j["final_pos_err_m"] = r.final_pos_err_m;
  j["max_pos_err_m"] = r.max_pos_err_m;
  j["max_yaw_err_deg"] = r.max_yaw_err_deg;
  j["ate"] = {{"trans_m", stats_json(r.ate.trans)}, {"rot_deg", stats_json(r.ate.rot)}};
  j["rpe_frames"] = Json::array();
  for (const m::FrameRpe& f : r.rpe_frames)
    j["rpe_frames"].push_back({{"delta_frames", f.delta},
                               {"trans_m", stats_json(f.errors.trans)},
                               {"rot_deg", stats_json(f.errors.rot)}});
  return j;
}

void run_eval(const EvalOptions& o) {
  m::EvaluationConfig config;
  config.association.max_diff_s = o.max_diff_s;
  config.association.offset_s = o.offset_s;
  config.alignment = m::parse_alignment(o.align);
  config.rpe_frame_deltas = o.deltas;
  const Loaded gt = load(o, o.gt_path, o.gt_times);
  const Loaded est = load(o, o.est_path, o.est_times);
  check_pair(o, config, gt, est);
  m::Evaluation r;
  try {
    r = m::evaluate(gt.traj, est.traj, config);
  } catch (const std::invalid_argument& e) {
    // E.g. the matched positions all on one line: no rotation to fit.
    const bool alignment = std::string(e.what()).rfind("umeyama", 0) == 0;
    throw std::invalid_argument("--gt " + o.gt_path + " and --est " + o.est_path + ": " + e.what() +
                                (alignment ? "; use --align origin or none" : ""));
  }
  std::cout << to_json(r, o, gt, est).dump(2) << '\n';
}

}  // namespace

void register_eval(CLI::App& app) {
  auto options = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Score an estimated trajectory against ground truth (metrics JSON on stdout)");
  cmd->add_option("--gt", options->gt_path, "Ground-truth trajectory file")->required();
  cmd->add_option("--est", options->est_path, "Estimated trajectory file")->required();
  cmd->add_option("--format", options->format, "File format")
      ->check(CLI::IsMember({"tum", "kitti"}))
      ->capture_default_str();
  cmd->add_option("--gt-times", options->gt_times, "KITTI: ground-truth times file");
  cmd->add_option("--est-times", options->est_times, "KITTI: estimate times file");
  cmd->add_option("--rate", options->kitti_rate_hz, "KITTI without times files: pose rate, Hz")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--align", options->align, "Alignment for the ATE")
      ->check(CLI::IsMember({"none", "se3", "sim3", "origin"}))
      ->capture_default_str();
  cmd->add_option("--max-diff", options->max_diff_s, "Largest stamp difference to associate, s")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--offset", options->offset_s, "Time offset added to the estimate, s")
      ->capture_default_str();
  cmd->add_option("--delta", options->deltas, "Extra RPE with these frame deltas (evo pairs)")
      ->check(CLI::PositiveNumber);
  cmd->callback([options] {
    try {
      run_eval(*options);
    } catch (const std::exception& e) {  // bad files, no matching stamps, too few poses
      std::cerr << "limo eval: " << e.what() << '\n';
      throw CLI::RuntimeError(kExitBadInput);
    }
  });
}

}  // namespace limo::sim::app
