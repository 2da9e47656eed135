// Absolute and relative pose errors, computed as evo computes them (evo/core/metrics.py).
#pragma once

#include <vector>

#include "limo/sim/metrics/statistics.hpp"
#include "limo/sim/metrics/trajectory.hpp"

namespace limo::sim::metrics {

/// Per-pose errors and their statistics.
struct PoseErrors {
  std::vector<double> trans_m;  ///< translation error per pose or pair, m
  std::vector<double> rot_deg;  ///< rotation angle error per pose or pair, deg
  ErrorStats trans;             ///< statistics of trans_m
  ErrorStats rot;               ///< statistics of rot_deg
};

/// APE: E_i = P_gt,i^-1 P_est,i on associated (and, if wanted, aligned) trajectories;
/// translation error ‖t(E_i)‖, rotation error angle(R(E_i)).
PoseErrors absolute_pose_error(const Trajectory& gt, const Trajectory& est);

enum class DeltaUnit {
  kFrames,   ///< delta counts poses
  kSeconds,  ///< delta is a time span
};

struct RpeConfig {
  double delta = 1.0;  ///< frames or s, see unit
  DeltaUnit unit = DeltaUnit::kFrames;
  bool all_pairs = false;  ///< frames: every i (true) or i = 0, delta, 2 delta (evo)
  double max_gap_s =
      0.25;  ///< s, seconds unit: pairs needing interpolation across a larger gap are skipped
};

/// RPE: E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) with Q ground truth, P estimate.
/// Frames: pairs (i, i + delta) as evo's filter_pairs_by_index. Seconds: every pose i with
/// t_i + delta inside the trajectory, paired with the poses at exactly t_i + delta, both
/// trajectories SE(3)-interpolated on their own stamps (so the span is always delta).
PoseErrors relative_pose_error(const Trajectory& gt, const Trajectory& est,
                               const RpeConfig& config);

}  // namespace limo::sim::metrics
