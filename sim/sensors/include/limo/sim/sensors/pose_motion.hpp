// Rigid motion over a time interval: the pose interpolated on SE(3) (slerp of the rotation, lerp
// of the translation) at any time inside it, the rotation's axis and angle taken once so that
// each pose costs one sine and one cosine (Eigen's slerp: an acos and two sines per call).
// The LiDAR's own motion over one scan call and the moving bodies' over one step use it.
#pragma once

#include <Eigen/Geometry>

namespace limo::sim::sensors {

struct PoseMotion {
  PoseMotion(double t_a, double t_b, const Eigen::Isometry3d& T_a, const Eigen::Isometry3d& T_b);
  double t_a, t_b;
  Eigen::Quaterniond q_a;
  Eigen::Vector3d p_a, p_b;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< of the rotation q_a^-1 q_b (unit)
  double angle = 0.0;                               ///< rad, its angle, in [0, pi]
  Eigen::Isometry3d at(double t) const;             ///< slerp / lerp, clamped to [t_a, t_b]
};

/// Pose at time t between (T_a, t_a) and (T_b, t_b): slerp of the rotation, lerp of the
/// translation.
Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& T_a, double t_a,
                                   const Eigen::Isometry3d& T_b, double t_b, double t);

}  // namespace limo::sim::sensors
