#include "limo/sim/metrics/incremental_error.hpp"

#include <limits>
#include <stdexcept>

namespace limo::sim::metrics {

IncrementalError incremental_error_on_grid(const Trajectory& gt, const Trajectory& est) {
  if (gt.size() != est.size())
    throw std::invalid_argument("incremental error: trajectories must share one grid");
  IncrementalError out;
  for (std::size_t t = 1; t < gt.size(); ++t) {
    // Thesis §6.3.1: position increments expressed in the previous body frame, compared.
    const Eigen::Vector3d dp_a = est.position(t) - est.position(t - 1);
    const Eigen::Vector3d dp_g = gt.position(t) - gt.position(t - 1);
    const Eigen::Vector3d e =
        est.poses[t - 1].linear().transpose() * dp_a - gt.poses[t - 1].linear().transpose() * dp_g;
    out.error_sum_m += e.norm();
    out.gt_length_m += dp_g.norm();
    ++out.steps;
  }
  out.relative_pct = out.gt_length_m > 0.0 ? 100.0 * out.error_sum_m / out.gt_length_m
                                           : std::numeric_limits<double>::quiet_NaN();
  return out;
}

IncrementalError incremental_error(const Trajectory& gt, const Trajectory& est,
                                   const IncrementalErrorConfig& config) {
  const auto [gt_grid, est_grid] = resample_common(gt, est, config.grid_rate_hz);
  return incremental_error_on_grid(gt_grid, est_grid);
}

}  // namespace limo::sim::metrics
