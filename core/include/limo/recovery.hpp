// Divergence detection and recovery (issue #20): a crash saturates the IMU for tens of
// milliseconds and leaves the filter with a velocity metres per second off and biases that
// absorbed the impact. The filter, which believes its velocity to a few cm/s, then pulls the
// pose back a little each slice and drifts for good; the slices it maps meanwhile corrupt the
// map it registers against.
//
// The monitor watches each slice for two signs:
//  - the IMU saturated in the slice (its input is clipped: the prediction is unknown), or
//  - the registration went bad: `suspect_updates` updates in a row, each with enough matches,
//    whose residual RMS is above `residual_factor` times the median of the recent healthy
//    updates (and above `residual_floor`).
// Either makes the run *disturbed* and asks for a reset (the residual test is off by default,
// RecoveryParams::suspect_updates = 0): the filter's velocity std becomes at least vel_std
// so that the next registrations re-estimate it, the pose uncertainty grows (pos_std,
// rot_std) so that they may move it, pose, velocity and biases lose their correlations with
// the rest, and the biases go back to their value
// from before the event (a bias does not jump in a crash; what moved it was the clipped
// input). While disturbed, and from `lookback` before the onset, slices stay out of the map.
// The disturbance ends after `settle_updates` updates in a row with the velocity std at or
// below `settle_vel_std` (the registrations have re-estimated it; with the residual test on,
// a suspect update restarts the count).
#pragma once

#include <cstdint>
#include <deque>

#include "limo/localizer.hpp"
#include "limo/params.hpp"

namespace limo {

struct RecoveryCounters {
  std::uint64_t events = 0;             ///< disturbances begun (saturation or bad registration)
  std::uint64_t saturation_events = 0;  ///< of them, begun by a saturated IMU
  std::uint64_t resets = 0;             ///< filter resets asked for
  std::uint64_t recovered = 0;          ///< disturbances ended (settled)
  std::uint64_t disturbed_slices = 0;   ///< slices processed while disturbed
  double disturbed_s = 0.0;             ///< s, time spent disturbed
  double first_onset_t = -1.0;          ///< s, onset of the first event (-1: none)
  double last_recovered_t = -1.0;       ///< s, end of the last recovered event (-1: none)
};

class DivergenceMonitor {
 public:
  explicit DivergenceMonitor(const RecoveryParams& params = {}) : params_(params) {}

  struct Verdict {
    bool reset = false;      ///< reset the filter now (Odometry::recover)
    bool onset = false;      ///< a disturbance began at this slice
    bool disturbed = false;  ///< keep this slice out of the map
  };

  /// One processed slice ending at t (length dt): whether the IMU saturated in it and the
  /// update's result (not updated: no evidence, nothing changes but the time).
  /// `velocity_std`: the filter's velocity std after the update (m/s, its largest axis).
  Verdict observe(double t, double dt, bool saturated, const LocalizerResult& result,
                  double velocity_std = 0.0);

  bool disturbed() const { return disturbed_; }
  /// m, median residual RMS of the recent healthy updates (0 before any; kept only with the
  /// residual test on, RecoveryParams::suspect_updates > 0).
  double baseline() const;
  /// s, onset of the current (or last) disturbance.
  double onset() const { return onset_; }
  const RecoveryCounters& counters() const { return counters_; }

 private:
  bool suspect(const LocalizerResult& r) const;

  RecoveryParams params_;
  std::deque<double> healthy_;  // residual RMS of the last baseline_updates healthy updates
  int suspect_run_ = 0;
  int healthy_run_ = 0;
  bool disturbed_ = false;
  double onset_ = -1.0;
  RecoveryCounters counters_;
};

/// The covariance and state after a reset (DivergenceMonitor's header): velocity, position
/// and rotation decorrelated from the rest, their variances vel_std^2, P_pos + pos_std^2 and
/// P_rot + rot_std^2; the biases `bias_gyr`, `bias_acc` with their covariance `P_bias`
/// (gyro then accelerometer, 6x6), decorrelated too. Gravity, extrinsics and the time offset
/// keep their values and mutual covariance.
void reset_for_recovery(State& x, Covariance& P, const RecoveryParams& params,
                        const Eigen::Vector3d& bias_gyr, const Eigen::Vector3d& bias_acc,
                        const Eigen::Matrix<double, 6, 6>& P_bias);

}  // namespace limo
