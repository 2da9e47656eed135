// Segment drift by the KITTI odometry benchmark's method (devkit evaluate_odometry.cpp),
// on short segments for short tracks.
#pragma once

#include <cstddef>
#include <vector>

#include "limo/sim/metrics/trajectory.hpp"

namespace limo::sim::metrics {

struct KittiDriftConfig {
  std::vector<double> lengths_m = {10, 20, 30, 40, 50, 60, 70, 80};  ///< m, segment lengths
  std::size_t step_frames = 10;  ///< start a segment at every step_frames-th pose
};

struct KittiDrift {
  double trans_pct = 0.0;      ///< mean over segments of ‖t(E)‖ / L * 100
  double rot_deg_per_m = 0.0;  ///< mean over segments of angle(R(E)) / L, deg/m
  std::size_t segments = 0;    ///< NaN figures when 0 (trajectory shorter than all lengths)
};

/// For each start frame i (every step_frames) and length L: j is the first pose whose
/// ground-truth path distance from i is >= L; E = (P_i^-1 P_j)^-1 (Q_i^-1 Q_j) with Q ground
/// truth, P estimate. Inputs must be associated (same length, pose k matching pose k).
/// (The devkit uses "> L"; ">=" makes exact test cases exact and differs only on ties.)
KittiDrift kitti_drift(const Trajectory& gt, const Trajectory& est,
                       const KittiDriftConfig& config = {});

}  // namespace limo::sim::metrics
