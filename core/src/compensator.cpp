#include "limo/compensator.hpp"

#include <algorithm>

#include "limo/kinematics.hpp"

namespace limo {

std::vector<Eigen::Vector3d> Compensator::deskew(std::span<const Point> points,
                                                 std::span<const State> states,
                                                 std::span<const ImuSample> imu,
                                                 double t_end) const {
  std::vector<Eigen::Vector3d> out;
  if (points.empty() || states.empty()) return out;
  const std::vector<State> chain = densify(states, imu, t_end);
  std::size_t hint = 0;
  const Eigen::Isometry3d T_imu_lidar = states.back().T_imu_lidar();
  const Eigen::Isometry3d T_end_inv =
      (pose_from_chain(chain, hint, t_end, imu) * T_imu_lidar).inverse();
  out.reserve(points.size());
  hint = 0;
  for (const Point& p : points) {
    // L(t_end) <- W <- B(t_p) <- L(t_p)
    const Eigen::Isometry3d T_world_lidar = pose_from_chain(chain, hint, p.t, imu) * T_imu_lidar;
    out.push_back(T_end_inv * (T_world_lidar * p.xyz()));
  }
  return out;
}

std::vector<Eigen::Vector3d> Compensator::to_world(std::span<const Point> points,
                                                   std::span<const State> states,
                                                   std::span<const ImuSample> imu) const {
  std::vector<Eigen::Vector3d> out;
  if (points.empty() || states.empty()) return out;
  const std::vector<State> chain = densify(states, imu, points.back().t);
  std::size_t hint = 0;
  const Eigen::Isometry3d T_imu_lidar = states.back().T_imu_lidar();
  out.reserve(points.size());
  for (const Point& p : points) {
    out.push_back(pose_from_chain(chain, hint, p.t, imu) * (T_imu_lidar * p.xyz()));
  }
  return out;
}

Eigen::Isometry3d Compensator::pose_at(double t, std::span<const State> states,
                                       std::span<const ImuSample> imu) const {
  if (states.empty()) return Eigen::Isometry3d::Identity();
  const std::vector<State> chain = densify(states, imu, t);
  std::size_t hint = 0;
  return pose_from_chain(chain, hint, t, imu);
}

std::vector<State> Compensator::densify(std::span<const State> states,
                                        std::span<const ImuSample> imu, double t_end) {
  std::vector<State> chain;
  for (std::size_t i = 0; i < states.size(); ++i) {
    chain.push_back(states[i]);
    const double until = i + 1 < states.size() ? std::min(states[i + 1].t, t_end) : t_end;
    if (until <= states[i].t) continue;
    std::vector<State> between = integrate_through(states[i], imu, until);
    if (i + 1 < states.size() && !between.empty()) between.pop_back();  // the next given state
    chain.insert(chain.end(), between.begin(), between.end());
  }
  return chain;
}

Eigen::Isometry3d Compensator::pose_from_chain(const std::vector<State>& chain, std::size_t& hint,
                                               double t, std::span<const ImuSample> imu) {
  // Points come in time order: walk the hint forward instead of searching each time.
  if (hint >= chain.size() || chain[hint].t > t) hint = 0;
  while (hint + 1 < chain.size() && chain[hint + 1].t <= t) ++hint;
  const State& node = chain[hint];
  const double dt = t - node.t;
  if (dt == 0.0) return node.T_world_imu();
  return integrate(node, interpolate(imu, node.t + 0.5 * dt), dt).T_world_imu();
}

}  // namespace limo
