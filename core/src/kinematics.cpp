#include "limo/kinematics.hpp"

#include <algorithm>

#include "limo/so3.hpp"

namespace limo {

ImuSample interpolate(std::span<const ImuSample> samples, double t) {
  if (samples.empty()) return ImuSample{t, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  if (t <= samples.front().t) return ImuSample{t, samples.front().acc, samples.front().gyr};
  if (t >= samples.back().t) return ImuSample{t, samples.back().acc, samples.back().gyr};
  auto hi = std::upper_bound(samples.begin(), samples.end(), t,
                             [](double time, const ImuSample& s) { return time < s.t; });
  auto lo = std::prev(hi);
  const double span = hi->t - lo->t;
  const double w = span > 0.0 ? (t - lo->t) / span : 0.0;
  return ImuSample{t, (1.0 - w) * lo->acc + w * hi->acc, (1.0 - w) * lo->gyr + w * hi->gyr};
}

State integrate(const State& x, const ImuSample& u, double dt) {
  State y = x;
  const Eigen::Matrix3d R = x.q_world_imu.toRotationMatrix();
  const Eigen::Vector3d w = u.gyr - x.bias_gyr;
  // The specific force is rotated with the attitude at mid-step (second-order accurate).
  const Eigen::Vector3d acc_world = R * (so3::exp(0.5 * dt * w) * (u.acc - x.bias_acc)) + x.gravity;
  y.t = x.t + dt;
  y.q_world_imu = Eigen::Quaterniond(R * so3::exp(w * dt)).normalized();
  y.p_world_imu = x.p_world_imu + x.v_world * dt + 0.5 * acc_world * dt * dt;
  y.v_world = x.v_world + acc_world * dt;
  y.corrected = false;
  return y;
}

void for_each_imu_step(double t_begin, double t_end, std::span<const ImuSample> samples,
                       const std::function<void(double, double, const ImuSample&)>& step) {
  double ta = t_begin;
  auto it = std::upper_bound(samples.begin(), samples.end(), t_begin,
                             [](double time, const ImuSample& s) { return time < s.t; });
  while (ta < t_end) {
    const double tb = (it != samples.end() && it->t < t_end) ? it->t : t_end;
    if (tb > ta) step(ta, tb, interpolate(samples, 0.5 * (ta + tb)));
    ta = tb;
    if (it != samples.end()) ++it;
  }
}

std::vector<State> integrate_through(const State& x, std::span<const ImuSample> samples,
                                     double t_end) {
  std::vector<State> out;
  State cur = x;
  for_each_imu_step(x.t, t_end, samples, [&](double ta, double tb, const ImuSample& u) {
    cur = integrate(cur, u, tb - ta);
    cur.t = tb;
    out.push_back(cur);
  });
  return out;
}

}  // namespace limo
