#include "limo/sim/metrics/pose_error.hpp"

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
    std::size_t j = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double target = gt.stamps[i] + config.delta;
      // j moves forward only: the first stamp at or after the target, or the one before it.
      while (j + 1 < n && gt.stamps[j] < target) ++j;
      std::size_t best = j;
      if (j > i + 1 && std::abs(gt.stamps[j - 1] - target) < std::abs(gt.stamps[j] - target))
        best = j - 1;
      if (best > i && std::abs(gt.stamps[best] - target) <= config.time_tolerance_s)
        add(out, relative_error(gt, est, i, best));
    }
  }
  finish(out);
  return out;
}

}  // namespace limo::sim::metrics
