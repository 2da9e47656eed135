#include "limo/accumulator.hpp"

#include <limits>

namespace limo {

namespace {
constexpr double kNoTime = -std::numeric_limits<double>::infinity();
}

void Accumulator::add(const State& x) {
  if (!states_.empty()) {
    if (x.t < states_.back().t) return;
    if (x.t == states_.back().t) {
      states_.replace_back(x);
      return;
    }
  }
  states_.push(x);
}

std::vector<ImuSample> Accumulator::imu_covering(double t1, double t2) const {
  std::vector<ImuSample> out;
  if (auto before = imu_.at_or_before(t1)) out.push_back(*before);
  for (const ImuSample& s : imu_.between(t1, t2)) out.push_back(s);
  if (auto next = imu_.after(t2)) out.push_back(*next);
  return out;
}

double Accumulator::newest_point_time() const {
  return points_.empty() ? kNoTime : points_.back().t;
}
double Accumulator::newest_imu_time() const {
  return imu_.empty() ? kNoTime : imu_.back().t;
}
double Accumulator::newest_state_time() const {
  return states_.empty() ? kNoTime : states_.back().t;
}

void Accumulator::release(double finished_time) {
  const double cutoff = finished_time - params_.horizon;
  points_.release_before(cutoff);
  states_.release_before(cutoff);
  // Keep one IMU sample at or before the cutoff so integration from there stays possible.
  if (auto keep = imu_.at_or_before(cutoff)) imu_.release_before(keep->t);
}

}  // namespace limo
