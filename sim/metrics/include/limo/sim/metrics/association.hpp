// Timestamp association of two trajectories, by evo's rule (evo/core/sync.py).
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "limo/sim/metrics/trajectory.hpp"

namespace limo::sim::metrics {

struct AssociationConfig {
  double max_diff_s = 0.01;  ///< s, largest accepted |t_gt - (t_est + offset)|
  double offset_s = 0.0;     ///< s, added to the estimate's stamps before matching
};

/// The matched pairs, as indices into the inputs and as reduced trajectories.
struct Association {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  ///< (gt index, est index)
  Trajectory gt;                                           ///< matched ground-truth poses, in order
  Trajectory est;             ///< matched estimated poses (original stamps), same length
  std::size_t max_pairs = 0;  ///< size of the shorter input (evo's "of max. N possible")
};

/// For every pose of the shorter trajectory, the pose of the longer one whose stamp is closest
/// (the first of equally close ones), kept if within max_diff_s. This is evo's
/// `associate_trajectories` / `matching_time_indices`; like evo it does not forbid two poses of
/// the shorter trajectory from matching the same pose of the longer one.
/// Throws std::invalid_argument if nothing matches.
Association associate(const Trajectory& gt, const Trajectory& est,
                      const AssociationConfig& config = {});

}  // namespace limo::sim::metrics
