// Localizer (seed §5.2.3): an iterated error-state Kalman filter on the manifold
// SO(3) x R^3 x R^3 x R^3 x R^3 x R^3 x SO(3) x R^3 x R (in the spirit of IKFoM), driven by
// the IMU and corrected by point-to-plane residuals against the map.
//
// Error state (right perturbations, R = R_hat Exp(dtheta); everything else additive):
//   rotation of B in W, position, velocity, gyro bias, accel bias, gravity (R^3, in W),
//   extrinsic rotation of L in B, extrinsic translation of L in B, LiDAR-IMU time offset
//   (LiDAR clock minus IMU clock, s: a stamp s was taken at IMU time s - offset).
//
// Time offset (LI-Init, Zhu et al. 2022, estimates it the same way): the pipeline takes each
// slice's points with the offset of the filter's prior and deskews them; an offset larger by
// d means every point was taken d earlier, which moves its deskewed position by -d times its
// velocity at its own time. That velocity (Compensator::deskew_with_velocities) is the
// Jacobian's time-offset column. One scan alone hardly tells an offset from a pose error (both
// shift the scan along the motion); the IMU's prediction between scans does, as soon as the
// motion changes (acceleration, turns).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "limo/mapper.hpp"
#include "limo/params.hpp"
#include "limo/types.hpp"

namespace limo {

/// Offsets of the blocks of the error state.
inline constexpr int kRot = 0;
inline constexpr int kPos = 3;
inline constexpr int kVel = 6;
inline constexpr int kBiasGyr = 9;
inline constexpr int kBiasAcc = 12;
inline constexpr int kGravity = 15;
inline constexpr int kExtRot = 18;
inline constexpr int kExtPos = 21;
inline constexpr int kTimeOffset = 24;  ///< one dimension, s
inline constexpr int kStateDim = 25;
inline constexpr int kPoseDim = 6;  ///< rotation and position, the block analysed for degeneracy

using ErrorState = Eigen::Matrix<double, kStateDim, 1>;
using Covariance = Eigen::Matrix<double, kStateDim, kStateDim>;
using MeasurementRow = Eigen::Matrix<double, 1, kStateDim>;

/// x [+] dx.
State boxplus(const State& x, const ErrorState& dx);
/// a [-] b: the dx with boxplus(b, dx) == a.
ErrorState boxminus(const State& a, const State& b);

/// A plane fitted to map neighbours (the point-to-plane measurement's model).
struct PlaneFit {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< m
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  ///< columns: normal, across, along
  Eigen::Vector3d scatter = Eigen::Vector3d::Zero();   ///< m^2, sum of squares along each axis
  int n = 0;                                           ///< points fitted

  /// Least-squares plane; nullopt when the points lie along a line (spread across their main
  /// line below min_spread, m) or one is farther than max_distance (m) from the plane.
  static std::optional<PlaneFit> fit(std::span<const Eigen::Vector3d> points, double min_spread,
                                     double max_distance);
  Eigen::Vector3d normal() const { return axes.col(0); }
  /// Variance of the plane's height at q when each fitted point has the given variance across
  /// the surface: the least-squares prediction variance s^2 (1/n + d1^2/S1 + d2^2/S2), with
  /// d_k the in-plane offset of q from the centroid along axis k and S_k its scatter. A thin
  /// patch (one scan ring) extrapolated across its line gets a large variance.
  double height_variance(const Eigen::Vector3d& q, double point_variance) const;
  /// Variance of the distance of q to the plane when the ray from origin to q has a direction
  /// error of angular_sigma (rad, per axis across the ray): range^2 sigma^2 (1 - cos^2 i), i the
  /// angle between the ray and the normal. A plane seen edge-on from far feels it fully.
  double ray_variance(const Eigen::Vector3d& q, const Eigen::Vector3d& origin,
                      double angular_sigma) const;
};

/// Diagnostics of one update.
struct LocalizerResult {
  bool updated = false;    ///< false: too few matches, the state is the prediction
  bool converged = false;  ///< the last step was below the convergence threshold
  int iterations = 0;
  int points = 0;                 ///< points offered
  int matches = 0;                ///< point-to-plane matches at the last iteration
  int neighbour_searches = 0;     ///< map neighbour searches, over all iterations
  double residual_rms = 0.0;      ///< m, at the last iteration
  int degenerate_directions = 0;  ///< of the pose block, filled from the prediction
  Eigen::Matrix<double, kPoseDim, 1> pose_eigenvalues = Eigen::Matrix<double, kPoseDim, 1>::Zero();
  Eigen::Matrix<double, kPoseDim, 1> correction =
      Eigen::Matrix<double, kPoseDim, 1>::Zero();  ///< rad, m: pose change vs prediction
  double time_offset = 0.0;      ///< s, the LiDAR-IMU time offset after the update
  double time_offset_std = 0.0;  ///< s, its standard deviation after the update
};

class Localizer {
 public:
  Localizer(const LocalizerParams& params = {}, const ImuParams& imu = {});

  /// Start-up: gravity and gyro bias from static IMU samples (no orientation input).
  /// The world frame has z against gravity and the yaw of the IMU at start.
  /// The extrinsics and the LiDAR-IMU time offset (s) start at the given priors.
  void initialize(std::span<const ImuSample> static_samples, const Eigen::Isometry3d& T_imu_lidar,
                  double lidar_time_offset = 0.0);
  /// Sets the state and covariance directly.
  void reset(const State& x, const Covariance& P) {
    x_ = x;
    P_ = P;
  }
  /// The initial covariance from the parameters.
  Covariance initial_covariance() const;

  /// Propagates state and covariance with the IMU up to t_end; returns the state at each
  /// IMU sample time inside (t, t_end) and at t_end.
  /// `bridged`: the samples are a stand-in for a lost IMU (every step gets the gap densities).
  std::vector<State> predict(std::span<const ImuSample> imu, double t_end, bool bridged = false);

  /// Corrects the state with points (LiDAR frame, deskewed to the state's time, their stamps
  /// taken with the state's time offset) against the map; matches are recomputed at every
  /// iteration (seed §5.4.1): residuals and Jacobians at the iteration's estimate, and the
  /// neighbours of every point that moved at least LocalizerParams::rematch_distance since
  /// they were searched. `point_velocities` (m/s, same frame, one per point or none): how fast
  /// each deskewed point moves with its time; they observe the time offset (without them its
  /// column is zero). Throws std::invalid_argument when their count is neither 0 nor the
  /// points'.
  LocalizerResult update(std::span<const Eigen::Vector3d> points_lidar, const Mapper& map,
                         std::span<const Eigen::Vector3d> point_velocities = {});

  const State& state() const { return x_; }
  const Covariance& covariance() const { return P_; }
  long saturated_steps() const { return saturated_steps_; }
  /// Propagation steps inside an IMU gap longer than ImuParams::max_gap.
  long gap_steps() const { return gap_steps_; }

  // --- The model, public so that tests can check it against numerical differentiation ---
  /// Jacobian of the discrete propagation with respect to the error state.
  static Covariance transition_jacobian(const State& x, const ImuSample& u, double dt);
  /// Discrete process noise of one step (Kalibr densities; saturated axes inflated, and all
  /// axes to the gap densities when the step bridges an IMU gap, its input unknown).
  Covariance process_noise(const State& x, const ImuSample& u, double dt,
                           bool unknown_input = false) const;
  /// Jacobian of the point-to-plane residual n^T (R (R_il (p - dt u) + p_il) + p) + d at
  /// dt = 0, where dt is the time offset's change since the points were deskewed and u the
  /// point's velocity (LiDAR frame at the state's time; zero leaves the offset unobserved).
  static MeasurementRow plane_jacobian(
      const State& x, const Eigen::Vector3d& p_lidar, const Eigen::Vector3d& normal,
      const Eigen::Vector3d& velocity_lidar = Eigen::Vector3d::Zero());

 private:
  struct Matches;
  struct Neighbourhood;
  /// The plane of the map neighbours of q (world), or nullopt (too few, or no plane).
  std::optional<PlaneFit> fit_plane(const Eigen::Vector3d& q, const Mapper& map,
                                    std::vector<Eigen::Vector3d>& nbrs) const;
  /// Which points search their neighbours again in match().
  enum class Search { kMoved, kAll, kNone };
  /// The matches at x; `points_velocities` as in update(), `offset_change` the time offset
  /// of x minus the one the points were deskewed with (s).
  Matches match(const State& x, std::span<const Eigen::Vector3d> points_lidar,
                std::span<const Eigen::Vector3d> point_velocities, double offset_change,
                const Mapper& map, std::vector<Neighbourhood>& cache, Search search) const;
  /// Whether a point-to-plane residual r of a point at range (m) is a match.
  bool is_match(double r, double range) const;
  /// update() on the error-state dimensions `active` (in order; the others are frozen: the
  /// extrinsics and the time offset unless estimated).
  template <std::size_t N>
  LocalizerResult update_active(std::span<const Eigen::Vector3d> points_lidar,
                                std::span<const Eigen::Vector3d> point_velocities,
                                const Mapper& map, const std::array<int, N>& active);
  bool bridges_gap(std::span<const ImuSample> imu, double ta, double tb) const;
  Eigen::Vector3i saturated_axes_gyr(const ImuSample& u) const;
  Eigen::Vector3i saturated_axes_acc(const ImuSample& u) const;

  LocalizerParams params_;
  ImuParams imu_;
  State x_;
  Covariance P_ = Covariance::Identity();
  long saturated_steps_ = 0;
  long gap_steps_ = 0;
};

}  // namespace limo
