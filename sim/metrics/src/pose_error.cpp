#include "limo/sim/metrics/pose_error.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace limo::sim::metrics {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

void check_associated(const Trajectory& gt, const Trajectory& est) {
  if (gt.size() != est.size())
    throw std::invalid_argument("pose error: trajectories must be associated (same length)");
}

void add(PoseErrors& out, const Eigen::Isometry3d& E) {
  out.trans_m.push_back(E.translation().norm());
  out.rot_deg.push_back(rotation_angle(E.linear()) * kRadToDeg);
}

void finish(PoseErrors& out) {
  out.trans = error_stats(out.trans_m);
  out.rot = error_stats(out.rot_deg);
}

/// (Q_i^-1 Q_j)^-1 (P_i^-1 P_j): the estimate's motion from i to j seen from the truth's.
Eigen::Isometry3d relative_error(const Trajectory& gt, const Trajectory& est, std::size_t i,
                                 std::size_t j) {
  const Eigen::Isometry3d dQ = gt.poses[i].inverse() * gt.poses[j];
  const Eigen::Isometry3d dP = est.poses[i].inverse() * est.poses[j];
  return dQ.inverse() * dP;
}

/// Length of the stamp interval that holds t (0 if t is a stamp).
double bracket_gap(const Trajectory& traj, double t) {
  const auto it = std::lower_bound(traj.stamps.begin(), traj.stamps.end(), t);
  if (it == traj.stamps.end() || *it == t || it == traj.stamps.begin()) return 0.0;
  return *it - *(it - 1);
}

}  // namespace

PoseErrors absolute_pose_error(const Trajectory& gt, const Trajectory& est) {
  check_associated(gt, est);
  PoseErrors out;
  for (std::size_t i = 0; i < gt.size(); ++i) add(out, gt.poses[i].inverse() * est.poses[i]);
  finish(out);
  return out;
}

PoseErrors relative_pose_error(const Trajectory& gt, const Trajectory& est,
                               const RpeConfig& config) {
  check_associated(gt, est);
  PoseErrors out;
  const std::size_t n = gt.size();
  if (config.unit == DeltaUnit::kFrames) {
    if (!(config.delta >= 1.0) || config.delta != std::floor(config.delta))
      throw std::invalid_argument("RPE: a frame delta must be a whole number >= 1");
    const auto delta = static_cast<std::size_t>(config.delta);
    const std::size_t step = config.all_pairs ? 1 : delta;
    for (std::size_t i = 0; i + delta < n; i += step)
      add(out, relative_error(gt, est, i, i + delta));
  } else {
    if (!(config.delta > 0.0)) throw std::invalid_argument("RPE: a time delta must be > 0 s");
    for (std::size_t i = 0; i < n; ++i) {
      const double t_gt = gt.stamps[i] + config.delta, t_est = est.stamps[i] + config.delta;
      if (t_gt > gt.stamps.back() || t_est > est.stamps.back()) break;
      if (bracket_gap(gt, t_gt) > config.max_gap_s || bracket_gap(est, t_est) > config.max_gap_s)
        continue;
      const Eigen::Isometry3d dQ = gt.poses[i].inverse() * pose_at(gt, t_gt);
      const Eigen::Isometry3d dP = est.poses[i].inverse() * pose_at(est, t_est);
      add(out, dQ.inverse() * dP);
    }
  }
  finish(out);
  return out;
}

}  // namespace limo::sim::metrics
