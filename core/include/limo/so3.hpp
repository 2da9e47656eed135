// SO(3) and SE(3) helpers used by the filter, the compensator and the tests.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace limo::so3 {

/// [v]x: the skew-symmetric matrix with hat(v) * w = v.cross(w).
Eigen::Matrix3d hat(const Eigen::Vector3d& v);

/// Exp: rotation vector (axis * angle, rad) -> rotation matrix (Rodrigues).
Eigen::Matrix3d exp(const Eigen::Vector3d& phi);

/// Log: rotation matrix -> rotation vector, angle in [0, pi].
Eigen::Vector3d log(const Eigen::Matrix3d& R);

/// Right Jacobian J_r(phi): Exp(phi + d) ~= Exp(phi) Exp(J_r(phi) d).
Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& phi);

/// Inverse of the right Jacobian.
Eigen::Matrix3d right_jacobian_inverse(const Eigen::Vector3d& phi);

}  // namespace limo::so3
