// A timestamped sequence of poses T_world_body, and SE(3) interpolation along it.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace limo::sim::metrics {

/// Poses T_world_body at strictly increasing times (what TUM and KITTI files hold).
struct Trajectory {
  std::vector<double> stamps;            ///< s, strictly increasing
  std::vector<Eigen::Isometry3d> poses;  ///< T_world_body, one per stamp

  std::size_t size() const { return stamps.size(); }
  bool empty() const { return stamps.empty(); }
  void push_back(double t, const Eigen::Isometry3d& T_world_body);
  /// Position of pose i in the world, m.
  Eigen::Vector3d position(std::size_t i) const { return poses[i].translation(); }
  /// Sum of the distances between consecutive positions, m.
  double path_length() const;
  /// Throws std::invalid_argument unless sizes agree, stamps are finite and strictly increasing.
  void check() const;
};

/// Pose from rotation and translation.
Eigen::Isometry3d make_pose(const Eigen::Quaterniond& q, const Eigen::Vector3d& t);

/// SE(3) log: (rho, phi) with T = Exp([rho; phi]) (translation part first).
Eigen::Matrix<double, 6, 1> se3_log(const Eigen::Isometry3d& T);
/// SE(3) exp of xi = [rho; phi].
Eigen::Isometry3d se3_exp(const Eigen::Matrix<double, 6, 1>& xi);
/// Geodesic interpolation on SE(3): a * Exp(u * Log(a^-1 b)), u in [0, 1].
Eigen::Isometry3d interpolate_se3(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double u);

/// Pose at time t by SE(3) interpolation between the neighbouring samples.
/// Throws std::out_of_range if t is outside [front, back].
Eigen::Isometry3d pose_at(const Trajectory& traj, double t);

/// Both trajectories sampled on the grid t0, t0 + 1/rate, ... inside their common time span.
/// Returns empty trajectories if the spans do not overlap.
std::pair<Trajectory, Trajectory> resample_common(const Trajectory& a, const Trajectory& b,
                                                  double rate_hz);

/// Rotation angle of R, rad in [0, pi].
double rotation_angle(const Eigen::Matrix3d& R);
/// Heading (yaw about world z) of R, rad in (-pi, pi].
double yaw_of(const Eigen::Matrix3d& R);
/// Angle wrapped to (-pi, pi].
double wrap_angle(double a);

}  // namespace limo::sim::metrics
