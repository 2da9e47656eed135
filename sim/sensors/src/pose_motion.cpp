#include "limo/sim/sensors/pose_motion.hpp"

#include <algorithm>
#include <cmath>

namespace limo::sim::sensors {

Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& T_a, double t_a,
                                   const Eigen::Isometry3d& T_b, double t_b, double t) {
  return PoseMotion(t_a, t_b, T_a, T_b).at(t);
}

// The slerp's rotation from q_a to q_b as an axis and an angle, taken once per interval.
PoseMotion::PoseMotion(double t_a_, double t_b_, const Eigen::Isometry3d& T_a,
                       const Eigen::Isometry3d& T_b)
    : t_a(t_a_),
      t_b(t_b_),
      q_a(Eigen::Quaterniond(T_a.linear()).normalized()),
      p_a(T_a.translation()),
      p_b(T_b.translation()) {
  Eigen::Quaterniond dq = q_a.conjugate() * Eigen::Quaterniond(T_b.linear()).normalized();
  if (dq.w() < 0) dq.coeffs() = -dq.coeffs();  // the shorter way round, as slerp takes
  const double sin_half = dq.vec().norm();
  if (sin_half > 0) {
    axis = dq.vec() / sin_half;
    angle = 2.0 * std::atan2(sin_half, dq.w());
  }
}

Eigen::Isometry3d PoseMotion::at(double t) const {
  const double s = t_b > t_a ? std::clamp((t - t_a) / (t_b - t_a), 0.0, 1.0) : 1.0;
  const double x = 0.5 * s * angle;
  double c, sn;
  if (std::abs(x) < 0.01) {  // Taylor series, exact to double rounding here (x^7 / 7! < 2e-18)
    const double x2 = x * x;
    sn = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0));
    c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0));
  } else {
    sn = std::sin(x);
    c = std::cos(x);
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      (q_a * Eigen::Quaterniond(c, sn * axis.x(), sn * axis.y(), sn * axis.z())).toRotationMatrix();
  T.translation() = (1.0 - s) * p_a + s * p_b;
  return T;
}

}  // namespace limo::sim::sensors
