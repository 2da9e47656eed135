// IMU model: physics-rate specific force and angular rate in, noisy output-rate samples out.
#pragma once

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "limo/sim/sensors/random.hpp"
#include "limo/types.hpp"

namespace limo::sim::sensors {

/// Kalibr-style noise parameters (continuous-time densities; see the Kalibr wiki "IMU Noise
/// Model": discrete white-noise sigma = density / sqrt(dt), bias random-walk step sigma =
/// random_walk * sqrt(dt), dt = output sample interval).
struct ImuNoise {
  double accelerometer_noise_density = 2.0e-3;  ///< m/s^2/sqrt(Hz)
  double accelerometer_random_walk = 3.0e-3;    ///< m/s^3/sqrt(Hz)
  double gyroscope_noise_density = 1.7e-4;      ///< rad/s/sqrt(Hz)
  double gyroscope_random_walk = 2.0e-5;        ///< rad/s^2/sqrt(Hz)
  double accelerometer_turn_on_bias = 0.0;      ///< m/s^2, 1-sigma per axis of the initial bias
  double gyroscope_turn_on_bias = 0.0;          ///< rad/s, 1-sigma per axis of the initial bias
};

struct ImuConfig {
  double rate = 400.0;  ///< Hz, output rate (<= the physics rate it is fed at)
  ImuNoise noise;       ///< noise densities and biases
  double accelerometer_range = 16.0 * 9.80665;  ///< m/s^2, saturation per axis (+-)
  double gyroscope_range = 2000.0 * 3.14159265358979323846 / 180.0;  ///< rad/s, saturation (+-)
  double accelerometer_resolution = 0.0;  ///< m/s^2, quantisation step (0 = none)
  double gyroscope_resolution = 0.0;      ///< rad/s, quantisation step (0 = none)
  double timestamp_jitter = 0.0;  ///< s, 1-sigma Gaussian jitter of the stamps (kept increasing)
  std::uint64_t seed = 1;         ///< noise seed
  std::uint64_t stream = 0;       ///< independent stream id (one per IMU instance)
  void validate() const;          ///< throws std::invalid_argument naming the field
};

/// Averages consecutive samples over fixed output intervals (box filter), the decimation an IMU's
/// internal filter does. Interval k covers ((k-1)/rate, k/rate]; the output is the mean of the
/// inputs in it, stamped at the mean of their times (exact for signals linear in time).
class ImuDecimator {
 public:
  explicit ImuDecimator(double rate);
  /// Returns the averaged sample when an interval closes: at once if `in` lies on the
  /// interval's end, else when the first input of a later interval arrives.
  std::optional<limo::ImuSample> push(const limo::ImuSample& in);
  double rate() const { return rate_; }

 private:
  std::optional<limo::ImuSample> flush();
  double rate_;
  std::int64_t interval_ = 0;  ///< index k of the open interval
  bool open_ = false;
  int count_ = 0;
  double t_sum_ = 0.0;
  Eigen::Vector3d acc_sum_ = Eigen::Vector3d::Zero(), gyr_sum_ = Eigen::Vector3d::Zero();
};

/// The IMU: decimates the physics-rate truth, then adds turn-on bias, bias random walk, white
/// noise, saturation, quantisation and stamp jitter. One push per physics step.
class ImuModel {
 public:
  explicit ImuModel(const ImuConfig& config);

  /// Feed the true specific force (m/s^2, body frame, gravity included) and angular rate
  /// (rad/s) at time t; returns an output sample when an output interval closes.
  /// Throws std::invalid_argument on NaN or time going backwards.
  std::optional<limo::ImuSample> push(double t, const Eigen::Vector3d& specific_force,
                                      const Eigen::Vector3d& angular_rate);

  /// Current true biases (what an estimator should find).
  const Eigen::Vector3d& accelerometer_bias() const { return bias_acc_; }
  const Eigen::Vector3d& gyroscope_bias() const { return bias_gyr_; }
  const ImuConfig& config() const { return config_; }

 private:
  limo::ImuSample corrupt(const limo::ImuSample& truth);
  ImuConfig config_;
  ImuDecimator decimator_;
  Rng rng_;
  Eigen::Vector3d bias_acc_, bias_gyr_;
  double last_input_t_ = -1e300, last_output_t_ = -1e300;
};

}  // namespace limo::sim::sensors
