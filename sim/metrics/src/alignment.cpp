#include "limo/sim/metrics/alignment.hpp"

#include <stdexcept>

#include <Eigen/SVD>

namespace limo::sim::metrics {

Alignment parse_alignment(const std::string& name) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSE3;
  if (name == "sim3") return Alignment::kSim3;
  if (name == "origin") return Alignment::kOrigin;
  throw std::invalid_argument("unknown alignment '" + name + "' (none, se3, sim3, origin)");
}

std::string to_string(Alignment alignment) {
  switch (alignment) {
    case Alignment::kNone:
      return "none";
    case Alignment::kSE3:
      return "se3";
    case Alignment::kSim3:
      return "sim3";
    case Alignment::kOrigin:
      return "origin";
  }
  return "?";
}

Similarity umeyama(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                   bool with_scale) {
  const Eigen::Index n = source.cols();
  if (n != target.cols()) throw std::invalid_argument("umeyama: point counts differ");
  if (n < 3) throw std::invalid_argument("umeyama: needs at least 3 points");
  // Means and centred point sets (eqs. 34-35), cross-covariance (eq. 38).
  const Eigen::Vector3d mean_src = source.rowwise().mean();
  const Eigen::Vector3d mean_tgt = target.rowwise().mean();
  const Eigen::Matrix3Xd src = source.colwise() - mean_src;
  const Eigen::Matrix3Xd tgt = target.colwise() - mean_tgt;
  const Eigen::Matrix3d sigma = tgt * src.transpose() / static_cast<double>(n);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  if (d(1) <= 1e-12 * std::max(1.0, d(0)))
    throw std::invalid_argument("umeyama: points are collinear or coincident");
  // Reflection guard S (eq. 39), rotation (eq. 40), scale (eq. 42), translation (eq. 41).
  Eigen::Vector3d S = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) S(2) = -1.0;
  Similarity out;
  out.R = svd.matrixU() * S.asDiagonal() * svd.matrixV().transpose();
  const double var_src = src.squaredNorm() / static_cast<double>(n);
  out.scale = with_scale ? d.dot(S) / var_src : 1.0;
  out.t = mean_tgt - out.scale * out.R * mean_src;
  return out;
}

Trajectory transformed(const Trajectory& traj, const Similarity& S) {
  Trajectory out;
  for (std::size_t i = 0; i < traj.size(); ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = S.R * traj.poses[i].linear();
    T.translation() = S.scale * S.R * traj.position(i) + S.t;
    out.push_back(traj.stamps[i], T);
  }
  return out;
}

Trajectory align(const Trajectory& gt, const Trajectory& est, Alignment alignment,
                 Similarity* used) {
  if (gt.size() != est.size() || gt.empty())
    throw std::invalid_argument("align: trajectories must be associated and non-empty");
  Similarity S;
  if (alignment == Alignment::kSE3 || alignment == Alignment::kSim3) {
    Eigen::Matrix3Xd src(3, est.size()), tgt(3, gt.size());
    for (std::size_t i = 0; i < est.size(); ++i) {
      src.col(static_cast<Eigen::Index>(i)) = est.position(i);
      tgt.col(static_cast<Eigen::Index>(i)) = gt.position(i);
    }
    S = umeyama(src, tgt, alignment == Alignment::kSim3);
  } else if (alignment == Alignment::kOrigin) {
    const Eigen::Isometry3d T = gt.poses.front() * est.poses.front().inverse();
    S.R = T.linear();
    S.t = T.translation();
  }
  if (used) *used = S;
  return transformed(est, S);
}

}  // namespace limo::sim::metrics
