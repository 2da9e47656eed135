// The thesis' incremental error (LIMO-Velo thesis §6.3.1).
#pragma once

#include <cstddef>

#include "limo/sim/metrics/trajectory.hpp"

namespace limo::sim::metrics {

struct IncrementalErrorConfig {
  double grid_rate_hz = 10.0;  ///< Hz, both trajectories are interpolated on this grid
};

struct IncrementalError {
  double relative_pct = 0.0;  ///< 100 * error_sum_m / gt_length_m (seed_relative_pct)
  double error_sum_m = 0.0;   ///< sum of ‖e_t‖, m
  double gt_length_m = 0.0;   ///< sum of ‖p_t^g - p_{t-1}^g‖, m
  std::size_t steps = 0;      ///< grid increments used
};

/// e_t = Q_{t-1,a}^-1 (p_t^a - p_{t-1}^a) - Q_{t-1,g}^-1 (p_t^g - p_{t-1}^g) on trajectories
/// that are already on a common grid (same stamps). relative_pct is NaN if gt does not move.
IncrementalError incremental_error_on_grid(const Trajectory& gt, const Trajectory& est);

/// The same after SE(3)-interpolating both trajectories on a grid at grid_rate_hz inside
/// their common time span (no alignment: the error is invariant to a rigid offset).
IncrementalError incremental_error(const Trajectory& gt, const Trajectory& est,
                                   const IncrementalErrorConfig& config = {});

}  // namespace limo::sim::metrics
