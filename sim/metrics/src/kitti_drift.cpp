#include "limo/sim/metrics/kitti_drift.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace limo::sim::metrics {

KittiDrift kitti_drift(const Trajectory& gt, const Trajectory& est,
                       const KittiDriftConfig& config) {
  if (gt.size() != est.size())
    throw std::invalid_argument("KITTI drift: trajectories must be associated (same length)");
  if (config.step_frames == 0) throw std::invalid_argument("KITTI drift: step_frames must be > 0");
  // Ground-truth path distance from the first pose (devkit trajectoryDistances).
  std::vector<double> dist(gt.size(), 0.0);
  for (std::size_t i = 1; i < gt.size(); ++i)
    dist[i] = dist[i - 1] + (gt.position(i) - gt.position(i - 1)).norm();

  double sum_t = 0.0, sum_r = 0.0;
  std::size_t segments = 0;
  for (std::size_t first = 0; first < gt.size(); first += config.step_frames) {
    for (const double length : config.lengths_m) {
      // First pose at least `length` metres of path further on (devkit lastFrameFromSegmentLength).
      const auto it = std::lower_bound(dist.begin() + first, dist.end(), dist[first] + length);
      if (it == dist.end()) continue;
      const auto last = static_cast<std::size_t>(it - dist.begin());
      const Eigen::Isometry3d delta_gt = gt.poses[first].inverse() * gt.poses[last];
      const Eigen::Isometry3d delta_est = est.poses[first].inverse() * est.poses[last];
      const Eigen::Isometry3d E = delta_est.inverse() * delta_gt;
      sum_t += E.translation().norm() / length;
      sum_r += rotation_angle(E.linear()) / length;
      ++segments;
    }
  }
  KittiDrift out;
  out.segments = segments;
  if (segments == 0) {
    out.trans_pct = out.rot_deg_per_m = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  out.trans_pct = 100.0 * sum_t / static_cast<double>(segments);
  out.rot_deg_per_m = sum_r / static_cast<double>(segments) * 180.0 / M_PI;
  return out;
}

}  // namespace limo::sim::metrics
