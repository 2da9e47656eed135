// Everything `limo eval` and the scenario runner report about an estimate against ground truth.
#pragma once

#include <cstddef>
#include <vector>

#include "limo/sim/metrics/alignment.hpp"
#include "limo/sim/metrics/association.hpp"
#include "limo/sim/metrics/incremental_error.hpp"
#include "limo/sim/metrics/kitti_drift.hpp"
#include "limo/sim/metrics/pose_error.hpp"
#include "limo/sim/metrics/trajectory.hpp"

namespace limo::sim::metrics {

struct EvaluationConfig {
  AssociationConfig association;          ///< timestamp matching
  Alignment alignment = Alignment::kSE3;  ///< for the ATE only
  std::vector<int> rpe_frame_deltas;      ///< frames, extra RPE figures (evo-style pairs)
  double rpe_time_delta_s = 1.0;          ///< s, the rpe_1s_* figures
  double rpe_max_gap_s = 0.25;            ///< s, no RPE pair interpolated across a larger stamp gap
  double grid_rate_hz = 10.0;             ///< Hz, grid for seed_relative_pct and the KITTI segments
  KittiDriftConfig kitti;                 ///< segments (on the grid: step_frames = 10 is every 1 s)
};

struct FrameRpe {
  int delta = 1;  ///< frames
  PoseErrors errors;
};

struct Evaluation {
  std::size_t gt_poses = 0, est_poses = 0;
  std::size_t matched_poses = 0;  ///< associated pairs
  std::size_t max_pairs = 0;      ///< poses of the shorter input
  double duration_s = 0.0;        ///< s, span of the matched poses
  double gt_length_m = 0.0;       ///< m, path length of the matched ground truth
  Similarity alignment;           ///< applied to the estimate for the ATE
  PoseErrors ate;                 ///< after alignment
  PoseErrors ate_unaligned;       ///< as given
  PoseErrors rpe_time;            ///< delta rpe_time_delta_s
  std::vector<FrameRpe> rpe_frames;
  IncrementalError incremental;  ///< seed_relative_pct (thesis §6.3.1)
  KittiDrift kitti_short;
  double final_pos_err_m = 0.0;  ///< unaligned, last matched pose
  double max_pos_err_m = 0.0;    ///< unaligned, over matched poses
  double max_yaw_err_deg = 0.0;  ///< unaligned, |heading difference| over matched poses
};

/// Associates, aligns and computes every figure. Throws std::invalid_argument when the
/// trajectories cannot be associated or are too short for an alignment.
Evaluation evaluate(const Trajectory& gt, const Trajectory& est,
                    const EvaluationConfig& config = {});

}  // namespace limo::sim::metrics
