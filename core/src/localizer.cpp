#include "limo/localizer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "limo/kinematics.hpp"
#include "limo/so3.hpp"

namespace limo {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using so3::hat;

/// Columns of the error state that the point-to-plane residual depends on, in the order of
/// the compact measurement rows: rotation, position, extrinsic rotation and translation, time
/// offset.
constexpr int kMeasuredDim = 13;
constexpr std::array<int, kMeasuredDim> kMeasuredColumns = [] {
  std::array<int, kMeasuredDim> columns{};
  int k = 0;
  for (const int block : {kRot, kPos, kExtRot, kExtPos}) {
    for (int i = 0; i < 3; ++i) columns[k++] = block + i;
  }
  columns[k] = kTimeOffset;
  return columns;
}();
using CompactRow = Eigen::Matrix<double, 1, kMeasuredDim>;

/// The error-state columns an update estimates, in order: always the IMU's (rotation to
/// gravity), then the extrinsics and the time offset when they are estimated.
constexpr int kImuStateDim = kGravity + 3;
template <bool kExtrinsics, bool kOffset>
constexpr auto active_columns() {
  std::array<int, kImuStateDim + (kExtrinsics ? 6 : 0) + (kOffset ? 1 : 0)> columns{};
  std::size_t k = 0;
  for (int i = 0; i < kImuStateDim; ++i) columns[k++] = i;
  if constexpr (kExtrinsics) {
    for (int i = kExtRot; i < kExtPos + 3; ++i) columns[k++] = i;
  }
  if constexpr (kOffset) columns[k++] = kTimeOffset;
  return columns;
}

Eigen::Quaterniond rotate(const Eigen::Quaterniond& q, const Vector3d& dtheta) {
  return Eigen::Quaterniond(q.toRotationMatrix() * so3::exp(dtheta)).normalized();
}

}  // namespace

std::optional<PlaneFit> PlaneFit::fit(std::span<const Vector3d> points, double min_spread,
                                      double max_distance) {
  PlaneFit p;
  p.n = int(points.size());
  if (p.n < 3) return std::nullopt;
  p.centroid.setZero();
  for (const Vector3d& x : points) p.centroid += x;
  p.centroid /= double(p.n);
  Matrix3d C = Matrix3d::Zero();
  for (const Vector3d& x : points) C += (x - p.centroid) * (x - p.centroid).transpose();
  Eigen::SelfAdjointEigenSolver<Matrix3d> es;
  es.computeDirect(C);
  p.axes = es.eigenvectors();
  p.scatter = es.eigenvalues().cwiseMax(0.0);
  // Points along a line leave the normal undetermined.
  if (p.scatter[1] < min_spread * min_spread * double(p.n)) return std::nullopt;
  for (const Vector3d& x : points) {
    if (std::abs(p.normal().dot(x - p.centroid)) > max_distance) return std::nullopt;
  }
  return p;
}

double PlaneFit::height_variance(const Vector3d& q, double point_variance) const {
  const Vector3d d = axes.transpose() * (q - centroid);
  return point_variance * (1.0 / n + d[1] * d[1] / std::max(scatter[1], 1e-12) +
                           d[2] * d[2] / std::max(scatter[2], 1e-12));
}

double PlaneFit::ray_variance(const Vector3d& q, const Vector3d& origin,
                              double angular_sigma) const {
  const Vector3d ray = q - origin;
  const double range2 = ray.squaredNorm();
  if (range2 <= 0.0) return 0.0;
  const double cos_i = normal().dot(ray) / std::sqrt(range2);
  return range2 * angular_sigma * angular_sigma * std::max(0.0, 1.0 - cos_i * cos_i);
}

State boxplus(const State& x, const ErrorState& dx) {
  State y = x;
  y.q_world_imu = rotate(x.q_world_imu, dx.segment<3>(kRot));
  y.p_world_imu += dx.segment<3>(kPos);
  y.v_world += dx.segment<3>(kVel);
  y.bias_gyr += dx.segment<3>(kBiasGyr);
  y.bias_acc += dx.segment<3>(kBiasAcc);
  y.gravity += dx.segment<3>(kGravity);
  y.q_imu_lidar = rotate(x.q_imu_lidar, dx.segment<3>(kExtRot));
  y.p_imu_lidar += dx.segment<3>(kExtPos);
  y.lidar_time_offset += dx[kTimeOffset];
  return y;
}

ErrorState boxminus(const State& a, const State& b) {
  ErrorState d;
  d.segment<3>(kRot) =
      so3::log(b.q_world_imu.toRotationMatrix().transpose() * a.q_world_imu.toRotationMatrix());
  d.segment<3>(kPos) = a.p_world_imu - b.p_world_imu;
  d.segment<3>(kVel) = a.v_world - b.v_world;
  d.segment<3>(kBiasGyr) = a.bias_gyr - b.bias_gyr;
  d.segment<3>(kBiasAcc) = a.bias_acc - b.bias_acc;
  d.segment<3>(kGravity) = a.gravity - b.gravity;
  d.segment<3>(kExtRot) =
      so3::log(b.q_imu_lidar.toRotationMatrix().transpose() * a.q_imu_lidar.toRotationMatrix());
  d.segment<3>(kExtPos) = a.p_imu_lidar - b.p_imu_lidar;
  d[kTimeOffset] = a.lidar_time_offset - b.lidar_time_offset;
  return d;
}

Localizer::Localizer(const LocalizerParams& params, const ImuParams& imu)
    : params_(params), imu_(imu), P_(initial_covariance()) {}

Covariance Localizer::initial_covariance() const {
  ErrorState sigma;
  sigma.segment<3>(kRot).setConstant(params_.init_rot_std);
  sigma.segment<3>(kPos).setConstant(params_.init_pos_std);
  sigma.segment<3>(kVel).setConstant(params_.init_vel_std);
  sigma.segment<3>(kBiasGyr).setConstant(params_.init_bias_gyr_std);
  sigma.segment<3>(kBiasAcc).setConstant(params_.init_bias_acc_std);
  sigma.segment<3>(kGravity).setConstant(params_.init_gravity_std);
  sigma.segment<3>(kExtRot).setConstant(params_.init_ext_rot_std);
  sigma.segment<3>(kExtPos).setConstant(params_.init_ext_pos_std);
  sigma[kTimeOffset] = params_.init_time_offset_std;
  return sigma.cwiseAbs2().asDiagonal();
}

void Localizer::initialize(std::span<const ImuSample> static_samples,
                           const Eigen::Isometry3d& T_imu_lidar, double lidar_time_offset) {
  Vector3d acc = Vector3d::Zero(), gyr = Vector3d::Zero();
  for (const ImuSample& s : static_samples) {
    acc += s.acc;
    gyr += s.gyr;
  }
  const double n = std::max<double>(1.0, double(static_samples.size()));
  acc /= n;
  gyr /= n;
  x_ = State{};
  x_.t = static_samples.empty() ? 0.0 : static_samples.back().t;
  // At rest the accelerometer reads -g in the body: align that direction with world +z.
  x_.q_world_imu = Eigen::Quaterniond::FromTwoVectors(acc, Vector3d::UnitZ());
  x_.gravity = Vector3d(0.0, 0.0, -acc.norm());
  x_.bias_gyr = gyr;
  x_.q_imu_lidar = Eigen::Quaterniond(T_imu_lidar.linear()).normalized();
  x_.p_imu_lidar = T_imu_lidar.translation();
  x_.lidar_time_offset = lidar_time_offset;
  P_ = initial_covariance();
  if (params_.estimate_extrinsics && params_.lever_arm_start_coupling) {
    // The first rotation is mapped with the prior extrinsics, so the map fixes where the LiDAR
    // starts, not the IMU: an error e in the extrinsic translation is an error -R e in the
    // IMU's start position relative to the map. Without this correlation the first update
    // pins the lever arm to its prior, since the start position is known to init_pos_std.
    const Matrix3d R = x_.q_world_imu.toRotationMatrix();
    const Matrix3d Pt = P_.block<3, 3>(kExtPos, kExtPos);
    P_.block<3, 3>(kPos, kPos) += R * Pt * R.transpose();
    P_.block<3, 3>(kPos, kExtPos) = -R * Pt;
    P_.block<3, 3>(kExtPos, kPos) = -Pt * R.transpose();
  }
}

Eigen::Vector3i Localizer::saturated_axes_gyr(const ImuSample& u) const {
  return (u.gyr.array().abs() >= imu_.saturation_margin * imu_.gyr_range).cast<int>();
}
Eigen::Vector3i Localizer::saturated_axes_acc(const ImuSample& u) const {
  return (u.acc.array().abs() >= imu_.saturation_margin * imu_.acc_range).cast<int>();
}

std::vector<State> Localizer::predict(std::span<const ImuSample> imu, double t_end, bool bridged) {
  std::vector<State> out;
  for_each_imu_step(x_.t, t_end, imu, [&](double ta, double tb, const ImuSample& u) {
    const double dt = tb - ta;
    const bool gap = bridged || bridges_gap(imu, ta, tb);
    const Covariance F = transition_jacobian(x_, u, dt);
    const Covariance Q = process_noise(x_, u, dt, gap);
    if (saturated_axes_gyr(u).any() || saturated_axes_acc(u).any()) ++saturated_steps_;
    if (gap) ++gap_steps_;
    x_ = integrate(x_, u, dt);
    x_.t = tb;
    P_ = F * P_ * F.transpose() + Q;
    out.push_back(x_);
  });
  return out;
}

bool Localizer::bridges_gap(std::span<const ImuSample> imu, double ta, double tb) const {
  // The samples around the step: the last at or before ta and the first at or after tb.
  const auto after_ta = std::upper_bound(imu.begin(), imu.end(), ta,
                                         [](double t, const ImuSample& s) { return t < s.t; });
  const auto from_tb = std::lower_bound(imu.begin(), imu.end(), tb,
                                        [](const ImuSample& s, double t) { return s.t < t; });
  const double t_before = after_ta == imu.begin() ? ta : std::prev(after_ta)->t;
  const double t_after = from_tb == imu.end() ? tb : from_tb->t;
  return t_after - t_before > imu_.max_gap;
}

Covariance Localizer::transition_jacobian(const State& x, const ImuSample& u, double dt) {
  const Matrix3d R = x.q_world_imu.toRotationMatrix();
  const Vector3d w = u.gyr - x.bias_gyr;
  const Vector3d a = u.acc - x.bias_acc;
  const Matrix3d I = Matrix3d::Identity();
  Covariance F = Covariance::Identity();
  // Rotation: R' = R Exp(dtheta) Exp((w - dbg) dt).
  F.block<3, 3>(kRot, kRot) = so3::exp(-w * dt);
  F.block<3, 3>(kRot, kBiasGyr) = -so3::right_jacobian(w * dt) * dt;
  // Velocity: v' = v + (R Exp(dtheta) M (a - dba) + g) dt, M = Exp((w - dbg) dt / 2), and
  // d(M a)/d(dbg) = M [a]x J_r(w dt / 2) dt / 2.
  const Matrix3d M = so3::exp(0.5 * dt * w);
  const Matrix3d dacc_drot = -R * hat(M * a);
  const Matrix3d dacc_dbg = R * M * hat(a) * so3::right_jacobian(0.5 * dt * w) * (0.5 * dt);
  const Matrix3d dacc_dba = -R * M;
  F.block<3, 3>(kVel, kRot) = dacc_drot * dt;
  F.block<3, 3>(kVel, kBiasGyr) = dacc_dbg * dt;
  F.block<3, 3>(kVel, kBiasAcc) = dacc_dba * dt;
  F.block<3, 3>(kVel, kGravity) = I * dt;
  // Position: p' = p + v dt + (R Exp(dtheta) M (a - dba) + g) dt^2 / 2.
  F.block<3, 3>(kPos, kVel) = I * dt;
  F.block<3, 3>(kPos, kRot) = 0.5 * dacc_drot * dt * dt;
  F.block<3, 3>(kPos, kBiasGyr) = 0.5 * dacc_dbg * dt * dt;
  F.block<3, 3>(kPos, kBiasAcc) = 0.5 * dacc_dba * dt * dt;
  F.block<3, 3>(kPos, kGravity) = 0.5 * I * dt * dt;
  return F;
}

Covariance Localizer::process_noise(const State& x, const ImuSample& u, double dt,
                                    bool unknown_input) const {
  // Kalibr: white noise of density s gives variance s^2 / dt per sample, i.e. s^2 dt once
  // integrated over dt; a random walk of density s_b gives s_b^2 dt per step.
  Vector3d gyr_density = Vector3d::Constant(imu_.gyr_noise_density);
  Vector3d acc_density = Vector3d::Constant(imu_.acc_noise_density);
  const Eigen::Vector3i sat_g = saturated_axes_gyr(u), sat_a = saturated_axes_acc(u);
  for (int i = 0; i < 3; ++i) {
    // A clipped axis reads less than the truth: let the LiDAR correct it.
    if (sat_g[i]) gyr_density[i] = std::max(gyr_density[i], imu_.gyr_saturated_density);
    if (sat_a[i]) acc_density[i] = std::max(acc_density[i], imu_.acc_saturated_density);
  }
  if (unknown_input) {
    // Inside an IMU gap the bridged sample is a guess: let the LiDAR carry the state.
    gyr_density = gyr_density.cwiseMax(imu_.gyr_gap_density);
    acc_density = acc_density.cwiseMax(imu_.acc_gap_density);
  }
  const Matrix3d R = x.q_world_imu.toRotationMatrix();
  const Matrix3d Qa_body = (acc_density.cwiseAbs2() * dt).asDiagonal();
  const Matrix3d Qv = R * Qa_body * R.transpose();
  Covariance Q = Covariance::Zero();
  Q.block<3, 3>(kRot, kRot) = (gyr_density.cwiseAbs2() * dt).asDiagonal();
  Q.block<3, 3>(kVel, kVel) = Qv;
  Q.block<3, 3>(kPos, kPos) = 0.25 * dt * dt * Qv;
  Q.block<3, 3>(kPos, kVel) = 0.5 * dt * Qv;
  Q.block<3, 3>(kVel, kPos) = 0.5 * dt * Qv;
  Q.block<3, 3>(kBiasGyr, kBiasGyr) =
      Matrix3d::Identity() * imu_.gyr_random_walk * imu_.gyr_random_walk * dt;
  Q.block<3, 3>(kBiasAcc, kBiasAcc) =
      Matrix3d::Identity() * imu_.acc_random_walk * imu_.acc_random_walk * dt;
  if (params_.estimate_time_offset) {
    Q(kTimeOffset, kTimeOffset) =
        params_.time_offset_random_walk * params_.time_offset_random_walk * dt;
  }
  return Q;
}

MeasurementRow Localizer::plane_jacobian(const State& x, const Vector3d& p_lidar,
                                         const Vector3d& normal, const Vector3d& velocity_lidar) {
  const Matrix3d R = x.q_world_imu.toRotationMatrix();
  const Matrix3d R_il = x.q_imu_lidar.toRotationMatrix();
  const Vector3d p_body = R_il * p_lidar + x.p_imu_lidar;
  MeasurementRow H = MeasurementRow::Zero();
  H.segment<3>(kRot) = -normal.transpose() * R * hat(p_body);
  H.segment<3>(kPos) = normal.transpose();
  H.segment<3>(kExtRot) = -normal.transpose() * R * R_il * hat(p_lidar);
  H.segment<3>(kExtPos) = normal.transpose() * R;
  // A larger offset: the point was taken earlier, its deskewed position moves by -u per second.
  H[kTimeOffset] = -normal.dot(R * (R_il * velocity_lidar));
  return H;
}

/// The point-to-plane measurement at one linearisation point.
struct Localizer::Matches {
  std::vector<CompactRow> H;  // columns: kMeasuredBlocks
  std::vector<double> r;      // residuals, m
  std::vector<double> w;      // weights: lidar_noise / (variance of the residual)
  int searches = 0;           // neighbour searches done for these matches
};

std::optional<PlaneFit> Localizer::fit_plane(const Vector3d& q, const Mapper& map,
                                             std::vector<Vector3d>& nbrs) const {
  map.nearest(q, params_.num_neighbours, params_.max_neighbour_distance, nbrs);
  if (int(nbrs.size()) < params_.num_neighbours) return std::nullopt;
  std::optional<PlaneFit> plane =
      PlaneFit::fit(nbrs, params_.min_plane_spread, params_.plane_threshold);
  if (plane || params_.wide_neighbours <= params_.num_neighbours) return plane;
  // Neighbours along a line are most often one scan ring of the ground (rings a metre or more
  // apart far from a low LiDAR): a wider neighbourhood reaches the next ring.
  map.nearest(q, params_.wide_neighbours, params_.max_neighbour_distance, nbrs);
  return PlaneFit::fit(nbrs, params_.min_plane_spread, params_.plane_threshold);
}

/// A point's plane from its last neighbour search, and where the point was then.
struct Localizer::Neighbourhood {
  bool searched = false;
  Vector3d q = Vector3d::Zero();  // world position at the search
  std::optional<PlaneFit> plane;  // nullopt: no plane there
};

bool Localizer::is_match(double r, double range) const {
  switch (params_.residual_gate) {
    case ResidualGate::kAbsolute:
      return std::abs(r) <= params_.max_residual;
    case ResidualGate::kRangeScaled:
      // Fast-LIO2's laserMapping.cpp: s = 1 - 0.9 |r| / sqrt(|p|) > 0.9.
      return 9.0 * std::abs(r) < std::sqrt(range);
  }
  return false;
}

Localizer::Matches Localizer::match(const State& x, std::span<const Eigen::Vector3d> points_lidar,
                                    std::span<const Eigen::Vector3d> point_velocities,
                                    double offset_change, const Mapper& map,
                                    std::vector<Neighbourhood>& cache, Search search) const {
  Matches m;
  m.H.reserve(points_lidar.size());
  m.r.reserve(points_lidar.size());
  cache.resize(points_lidar.size());
  const Eigen::Isometry3d T_world_lidar = x.T_world_imu() * x.T_imu_lidar();
  std::vector<Vector3d> nbrs;
  const Vector3d origin = T_world_lidar.translation();
  const double rematch2 = params_.rematch_distance * params_.rematch_distance;
  const bool with_velocities = !point_velocities.empty();
  for (std::size_t i = 0; i < points_lidar.size(); ++i) {
    const Vector3d u = with_velocities ? point_velocities[i] : Vector3d::Zero();
    // The point where x's time offset puts it (first order in the change since the deskew).
    const Vector3d p = points_lidar[i] - offset_change * u;
    const Vector3d q = T_world_lidar * p;
    Neighbourhood& nb = cache[i];
    // The neighbours are searched again unless the point moved less than rematch_distance
    // since they were found (then the search would find the same ones).
    const bool moved = (q - nb.q).squaredNorm() >= rematch2;
    if (!nb.searched || search == Search::kAll || (search == Search::kMoved && moved)) {
      nb.searched = true;
      nb.q = q;
      nb.plane = fit_plane(q, map, nbrs);
      ++m.searches;
    }
    const std::optional<PlaneFit>& plane = nb.plane;
    if (!plane) continue;
    const Vector3d normal = plane->normal();
    const double r = normal.dot(q - plane->centroid);
    if (!is_match(r, p.norm())) continue;
    const MeasurementRow H = plane_jacobian(x, p, normal, u);
    CompactRow h;
    for (int c = 0; c < kMeasuredDim; ++c) h[c] = H[kMeasuredColumns[c]];
    m.H.push_back(h);
    m.r.push_back(r);
    // Variance of the residual: the LiDAR's, the plane's prediction at q, and the ray's
    // direction error across the plane. The last keeps far planes seen edge-on from pinning
    // the attitude: a plane fitted to one scan ring contains the viewing ray (a ring is a cone
    // about the LiDAR), and a ring across a wall looks like a horizontal plane.
    const double variance = params_.lidar_noise + plane->height_variance(q, params_.map_noise) +
                            plane->ray_variance(q, origin, params_.angular_noise);
    m.w.push_back(params_.lidar_noise / variance);
  }
  return m;
}

LocalizerResult Localizer::update(std::span<const Eigen::Vector3d> points_lidar, const Mapper& map,
                                  std::span<const Eigen::Vector3d> point_velocities) {
  if (!point_velocities.empty() && point_velocities.size() != points_lidar.size()) {
    throw std::invalid_argument(
        "Localizer::update: point_velocities must be empty or one per point");
  }
  const auto& v = point_velocities;
  if (params_.estimate_extrinsics) {
    return params_.estimate_time_offset
               ? update_active(points_lidar, v, map, active_columns<true, true>())
               : update_active(points_lidar, v, map, active_columns<true, false>());
  }
  return params_.estimate_time_offset
             ? update_active(points_lidar, v, map, active_columns<false, true>())
             : update_active(points_lidar, v, map, active_columns<false, false>());
}

template <std::size_t N>
LocalizerResult Localizer::update_active(std::span<const Eigen::Vector3d> points_lidar,
                                         std::span<const Eigen::Vector3d> point_velocities,
                                         const Mapper& map, const std::array<int, N>& active) {
  constexpr int n = int(N);
  using MatrixN = Eigen::Matrix<double, n, n>;
  using VectorN = Eigen::Matrix<double, n, 1>;
  using Compact = Eigen::Matrix<double, kMeasuredDim, kMeasuredDim>;
  // compact[c]: the position of error-state column c among the active ones, -1 if frozen.
  std::array<int, kStateDim> compact;
  compact.fill(-1);
  for (int i = 0; i < n; ++i) compact[active[i]] = i;
  LocalizerResult result;
  result.points = int(points_lidar.size());
  const State prior = x_;
  MatrixN P_prior;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) P_prior(i, j) = P_(active[i], active[j]);
  const MatrixN P_prior_inv = P_prior.inverse();
  const double inv_noise = 1.0 / params_.lidar_noise;
  State xj = prior;
  MatrixN A;
  std::vector<double> abs_r;
  Eigen::VectorXd weights;
  std::vector<Neighbourhood> neighbourhoods;
  const bool after_convergence = params_.rematch == Rematch::kAfterConvergence;
  Search search = after_convergence ? Search::kAll : Search::kMoved;
  int converged_steps = 0;  // Rematch::kAfterConvergence: steps below the threshold so far
  for (int iter = 1; iter <= params_.max_iterations; ++iter) {
    // 1. Matches at the current estimate: residuals and Jacobians at every iteration; the
    //    neighbours as the rematch rule says.
    const Matches m =
        match(xj, points_lidar, point_velocities, xj.lidar_time_offset - prior.lidar_time_offset,
              map, neighbourhoods, search);
    result.matches = int(m.r.size());
    result.neighbour_searches += m.searches;
    if (result.matches < params_.min_matches || m.r.empty()) break;
    result.iterations = iter;
    result.updated = true;
    // Cauchy scale: on the first iteration at least the median residual, so that a poor
    // prediction (extrinsics far off, a long IMU gap) is still pulled in; from the second on
    // robust_scale, so that the estimate, found there, ignores the false planes.
    double scale = params_.robust_scale;
    if (scale > 0.0 && iter == 1) {
      abs_r.resize(m.r.size());
      for (std::size_t i = 0; i < m.r.size(); ++i) abs_r[i] = std::abs(m.r[i]);
      std::nth_element(abs_r.begin(), abs_r.begin() + abs_r.size() / 2, abs_r.end());
      scale = std::max(scale, abs_r[abs_r.size() / 2]);
    }
    const bool widened = scale > params_.robust_scale;  // no convergence until it is not
    const double c2 = scale * scale;
    // Cauchy weights (iteratively reweighted): large residuals count less.
    const Eigen::Index count = Eigen::Index(m.r.size());
    const Eigen::Map<const Eigen::VectorXd> r(m.r.data(), count);
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, kMeasuredDim, Eigen::RowMajor>> H(
        m.H.front().data(), count, kMeasuredDim);
    weights = Eigen::Map<const Eigen::VectorXd>(m.w.data(), count);
    if (c2 > 0.0) weights.array() /= 1.0 + r.array().square() / c2;
    const Compact HtH = H.transpose() * weights.asDiagonal() * H;
    const Eigen::Matrix<double, kMeasuredDim, 1> Htr = H.transpose() * weights.cwiseProduct(r);
    const double weight_sum = weights.sum();
    result.residual_rms = std::sqrt(r.squaredNorm() / double(count));
    // 2. Gauss-Newton step of the IEKF (IKFoM / Fast-LIO2 eq. 18, information form):
    //    min |x [-] x_prior|^2_P + |h(x)|^2_R around xj, over the active columns.
    const ErrorState delta = boxminus(xj, prior);
    VectorN delta_active;
    for (int i = 0; i < n; ++i) delta_active[i] = delta[active[i]];
    MatrixN G = MatrixN::Identity();  // d(xj [+] dx [-] prior)/d dx
    for (const int rot : {kRot, kExtRot}) {
      const int c = compact[rot];
      if (c >= 0) G.template block<3, 3>(c, c) = so3::right_jacobian_inverse(delta.segment<3>(rot));
    }
    A.noalias() = G.transpose() * P_prior_inv * G;
    VectorN b = G.transpose() * (P_prior_inv * delta_active);
    for (int mi = 0; mi < kMeasuredDim; ++mi) {
      const int ci = compact[kMeasuredColumns[mi]];
      if (ci < 0) continue;
      b[ci] += inv_noise * Htr[mi];
      for (int mj = 0; mj < kMeasuredDim; ++mj) {
        const int cj = compact[kMeasuredColumns[mj]];
        if (cj >= 0) A(ci, cj) += inv_noise * HtH(mi, mj);
      }
    }
    const VectorN dx_active = -A.ldlt().solve(b);
    ErrorState dx = ErrorState::Zero();
    for (int i = 0; i < n; ++i) dx[active[i]] = dx_active[i];
    State next = boxplus(xj, dx);
    // 3. Degeneracy (seed §5.1.1, Zhang et al. 2016): directions of the pose block of H^T H
    //    with small eigenvalues are taken from the prediction. H^T W H is normalised by the
    //    sum of the weights (the matches' count when unweighted), so that the robust kernel's
    //    down-weighting does not by itself make a direction look degenerate.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, kPoseDim, kPoseDim>> es(
        HtH.topLeftCorner<kPoseDim, kPoseDim>() / weight_sum);
    result.pose_eigenvalues = es.eigenvalues();
    result.degenerate_directions = 0;
    Eigen::Matrix<double, kPoseDim, 1> e = boxminus(next, prior).head<kPoseDim>();
    for (int k = 0; k < kPoseDim; ++k) {
      if (es.eigenvalues()[k] >= params_.degeneracy_threshold) continue;
      const Eigen::Matrix<double, kPoseDim, 1> v = es.eigenvectors().col(k);
      e -= v * v.dot(e);
      ++result.degenerate_directions;
    }
    if (result.degenerate_directions > 0) {
      next.q_world_imu = rotate(prior.q_world_imu, e.segment<3>(kRot));
      next.p_world_imu = prior.p_world_imu + e.segment<3>(kPos);
    }
    // 4. Converged when the step is small.
    const double step = boxminus(next, xj).norm();
    xj = next;
    const bool converged = step < params_.convergence && !widened;
    if (!after_convergence) {
      if (converged) {
        result.converged = true;
        break;
      }
      continue;
    }
    // Fast-LIO2's rule (IKFoM update_iterated_dyn_share_modified): search again only after a
    // converged step, and once more before the last iteration if none converged; stop after
    // the second converged step.
    converged_steps += converged;
    result.converged = converged_steps > 0;
    if (converged_steps > 1) break;
    const bool last_chance = converged_steps == 0 && iter == params_.max_iterations - 1;
    search = converged || last_chance ? Search::kAll : Search::kNone;
  }
  if (result.updated) {
    x_ = xj;
    const MatrixN P_post = A.inverse();
    // Frozen columns keep their covariance; their correlations with the rest are dropped.
    std::array<bool, kStateDim> frozen;
    for (int c = 0; c < kStateDim; ++c) frozen[c] = compact[c] < 0;
    for (int i = 0; i < kStateDim; ++i) {
      for (int j = 0; j < kStateDim; ++j) {
        if (!frozen[i] && !frozen[j]) {
          P_(i, j) = P_post(compact[i], compact[j]);
        } else if (frozen[i] != frozen[j]) {
          P_(i, j) = 0.0;
        }
      }
    }
    P_ = 0.5 * (P_ + P_.transpose()).eval();
    result.correction = boxminus(x_, prior).head<kPoseDim>();
  }
  result.time_offset = x_.lidar_time_offset;
  result.time_offset_std = std::sqrt(P_(kTimeOffset, kTimeOffset));
  return result;
}

}  // namespace limo
