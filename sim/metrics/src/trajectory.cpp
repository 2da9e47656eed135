#include "limo/sim/metrics/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace limo::sim::metrics {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d W;
  W << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return W;
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + hat(phi);
  return Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
}

Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

/// Left Jacobian V of SO(3): t = V rho in SE(3) Exp (Barfoot, State Estimation, eq. 7.86).
Eigen::Matrix3d left_jacobian(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const Eigen::Matrix3d W = hat(phi);
  if (a < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  const double a2 = a * a;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(a)) / a2 * W +
         (a - std::sin(a)) / (a2 * a) * W * W;
}

}  // namespace

void Trajectory::push_back(double t, const Eigen::Isometry3d& T_world_body) {
  stamps.push_back(t);
  poses.push_back(T_world_body);
}

double Trajectory::path_length() const {
  double length = 0.0;
  for (std::size_t i = 1; i < size(); ++i) length += (position(i) - position(i - 1)).norm();
  return length;
}

void Trajectory::check() const {
  if (stamps.size() != poses.size())
    throw std::invalid_argument("trajectory: " + std::to_string(stamps.size()) + " stamps but " +
                                std::to_string(poses.size()) + " poses");
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    if (!std::isfinite(stamps[i]))
      throw std::invalid_argument("trajectory: stamp " + std::to_string(i) + " is not finite");
    if (i > 0 && !(stamps[i] > stamps[i - 1]))
      throw std::invalid_argument("trajectory: stamp " + std::to_string(i) + " does not increase");
  }
}

Eigen::Isometry3d make_pose(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

Vector6d se3_log(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d phi = so3_log(T.linear());
  Vector6d xi;
  xi.head<3>() = left_jacobian(phi).inverse() * T.translation();
  xi.tail<3>() = phi;
  return xi;
}

Eigen::Isometry3d se3_exp(const Vector6d& xi) {
  const Eigen::Vector3d phi = xi.tail<3>();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = so3_exp(phi);
  T.translation() = left_jacobian(phi) * xi.head<3>();
  return T;
}

Eigen::Isometry3d interpolate_se3(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                  double u) {
  if (u <= 0.0) return a;
  if (u >= 1.0) return b;
  return a * se3_exp(u * se3_log(a.inverse() * b));
}

Eigen::Isometry3d pose_at(const Trajectory& traj, double t) {
  if (traj.empty() || t < traj.stamps.front() || t > traj.stamps.back())
    throw std::out_of_range("trajectory: time " + std::to_string(t) + " outside its span");
  const auto it = std::lower_bound(traj.stamps.begin(), traj.stamps.end(), t);
  const std::size_t j = static_cast<std::size_t>(it - traj.stamps.begin());
  if (traj.stamps[j] == t) return traj.poses[j];
  const std::size_t i = j - 1;
  const double u = (t - traj.stamps[i]) / (traj.stamps[j] - traj.stamps[i]);
  return interpolate_se3(traj.poses[i], traj.poses[j], u);
}

std::pair<Trajectory, Trajectory> resample_common(const Trajectory& a, const Trajectory& b,
                                                  double rate_hz) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("resample: rate must be > 0 Hz");
  std::pair<Trajectory, Trajectory> out;
  if (a.empty() || b.empty()) return out;
  const double t0 = std::max(a.stamps.front(), b.stamps.front());
  const double t1 = std::min(a.stamps.back(), b.stamps.back());
  // Grid times t0 + k / rate, computed from k (no accumulated rounding).
  for (std::size_t k = 0;; ++k) {
    const double t = t0 + static_cast<double>(k) / rate_hz;
    if (t > t1) break;
    out.first.push_back(t, pose_at(a, t));
    out.second.push_back(t, pose_at(b, t));
  }
  return out;
}

double rotation_angle(const Eigen::Matrix3d& R) {
  return Eigen::AngleAxisd(R).angle();
}

double yaw_of(const Eigen::Matrix3d& R) {
  return std::atan2(R(1, 0), R(0, 0));
}

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

}  // namespace limo::sim::metrics
