// Strapdown IMU kinematics shared by the Localizer (prediction) and the Compensator
// (deskewing), so both integrate the same way.
#pragma once

#include <functional>
#include <span>
#include <vector>

#include "limo/types.hpp"

namespace limo {

/// The IMU reading at time t, linearly interpolated between samples, held at the ends.
ImuSample interpolate(std::span<const ImuSample> samples, double t);

/// One nominal strapdown step of length dt with reading u (biases removed inside), the
/// specific force rotated with the mid-step attitude M = Exp((w - bg) dt / 2):
/// R' = R Exp((w - bg) dt), v' = v + (R M (a - ba) + g) dt, p' = p + v dt + (R M (a - ba) + g) dt^2
/// / 2.
State integrate(const State& x, const ImuSample& u, double dt);

/// Splits (t_begin, t_end] at the sample times and calls step(t_a, t_b, u) for every piece,
/// u being the interpolated reading at the piece's midpoint (second-order accurate).
void for_each_imu_step(double t_begin, double t_end, std::span<const ImuSample> samples,
                       const std::function<void(double, double, const ImuSample&)>& step);

/// States from x.t to t_end: one at each sample time inside (x.t, t_end) and one at t_end.
std::vector<State> integrate_through(const State& x, std::span<const ImuSample> samples,
                                     double t_end);

}  // namespace limo
