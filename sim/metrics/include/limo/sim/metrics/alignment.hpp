// Aligning an estimated trajectory to ground truth: Umeyama SE(3)/Sim(3), or the first pose.
#pragma once

#include <string>

#include <Eigen/Core>

#include "limo/sim/metrics/trajectory.hpp"

namespace limo::sim::metrics {

enum class Alignment {
  kNone,    ///< use the estimate as it is
  kSE3,     ///< Umeyama, rotation + translation
  kSim3,    ///< Umeyama, rotation + translation + scale
  kOrigin,  ///< move the estimate's first pose onto the ground truth's first pose
};

/// Parses "none", "se3", "sim3", "origin"; throws std::invalid_argument otherwise.
Alignment parse_alignment(const std::string& name);
std::string to_string(Alignment alignment);

/// A similarity transform x -> scale * R x + t.
struct Similarity {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  ///< m
  double scale = 1.0;
};

/// Least-squares similarity taking `source` points onto `target` points (columns),
/// Umeyama 1991, "Least-squares estimation of transformation parameters between two point
/// patterns", eqs. 40-42. Throws std::invalid_argument for fewer than 3 points or a
/// degenerate (collinear) configuration.
Similarity umeyama(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, bool with_scale);

/// Applies S to every pose: positions scale * R p + t, orientations R * R_pose.
Trajectory transformed(const Trajectory& traj, const Similarity& S);

/// `est` aligned to `gt` (same length, already associated); also returns the transform used.
Trajectory align(const Trajectory& gt, const Trajectory& est, Alignment alignment,
                 Similarity* used = nullptr);

}  // namespace limo::sim::metrics
