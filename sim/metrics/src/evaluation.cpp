#include "limo/sim/metrics/evaluation.hpp"

#include <algorithm>
#include <cmath>

namespace limo::sim::metrics {

Evaluation evaluate(const Trajectory& gt, const Trajectory& est, const EvaluationConfig& config) {
  Evaluation out;
  out.gt_poses = gt.size();
  out.est_poses = est.size();

  // Association by timestamp (evo's rule).
  const Association matched = associate(gt, est, config.association);
  const Trajectory& g = matched.gt;
  const Trajectory& e = matched.est;
  out.matched_poses = g.size();
  out.max_pairs = matched.max_pairs;
  out.duration_s = g.stamps.back() - g.stamps.front();
  out.gt_length_m = g.path_length();

  // ATE after alignment, and as given.
  out.ate = absolute_pose_error(g, align(g, e, config.alignment, &out.alignment));
  out.ate_unaligned = absolute_pose_error(g, e);

  // RPE over a time span and over frame deltas (invariant to a rigid alignment).
  RpeConfig rpe_time;
  rpe_time.unit = DeltaUnit::kSeconds;
  rpe_time.delta = config.rpe_time_delta_s;
  rpe_time.max_gap_s = config.rpe_max_gap_s;
  out.rpe_time = relative_pose_error(g, e, rpe_time);
  for (const int delta : config.rpe_frame_deltas) {
    RpeConfig rpe;
    rpe.delta = delta;
    out.rpe_frames.push_back({delta, relative_pose_error(g, e, rpe)});
  }

  // The thesis' incremental error and KITTI segment drift on a fixed grid, so the figures do
  // not depend on the estimate's output rate. The grid starts at the first matched stamp.
  const auto [g_grid, e_grid] = resample_common(g, e, config.grid_rate_hz);
  out.incremental = incremental_error_on_grid(g_grid, e_grid);
  out.kitti_short = kitti_drift(g_grid, e_grid, config.kitti);

  // Unaligned end and worst errors: both trajectories start in the same world frame.
  for (std::size_t i = 0; i < g.size(); ++i) {
    out.max_pos_err_m = std::max(out.max_pos_err_m, (g.position(i) - e.position(i)).norm());
    const double yaw_err = wrap_angle(yaw_of(e.poses[i].linear()) - yaw_of(g.poses[i].linear()));
    out.max_yaw_err_deg = std::max(out.max_yaw_err_deg, std::abs(yaw_err) * 180.0 / M_PI);
  }
  out.final_pos_err_m = (g.position(g.size() - 1) - e.position(e.size() - 1)).norm();
  return out;
}

}  // namespace limo::sim::metrics
