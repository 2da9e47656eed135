#include "limo/sim/sensors/imu_model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace limo::sim::sensors {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("ImuConfig: " + what);
}

bool finite(const Eigen::Vector3d& v) {
  return v.allFinite();
}

double quantise(double v, double step) {
  return step > 0 ? step * std::round(v / step) : v;
}

Eigen::Vector3d clip_and_quantise(const Eigen::Vector3d& v, double range, double step) {
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) out[i] = quantise(std::clamp(v[i], -range, range), step);
  return out;
}

}  // namespace

void ImuConfig::validate() const {
  require(std::isfinite(rate) && rate > 0,
          "rate must be > 0 Hz (got " + std::to_string(rate) + ")");
  const ImuNoise& n = noise;
  require(n.accelerometer_noise_density >= 0, "noise.accelerometer_noise_density must be >= 0");
  require(n.accelerometer_random_walk >= 0, "noise.accelerometer_random_walk must be >= 0");
  require(n.gyroscope_noise_density >= 0, "noise.gyroscope_noise_density must be >= 0");
  require(n.gyroscope_random_walk >= 0, "noise.gyroscope_random_walk must be >= 0");
  require(n.accelerometer_turn_on_bias >= 0, "noise.accelerometer_turn_on_bias must be >= 0");
  require(n.gyroscope_turn_on_bias >= 0, "noise.gyroscope_turn_on_bias must be >= 0");
  require(accelerometer_range > 0, "accelerometer_range must be > 0");
  require(gyroscope_range > 0, "gyroscope_range must be > 0");
  require(accelerometer_resolution >= 0, "accelerometer_resolution must be >= 0");
  require(gyroscope_resolution >= 0, "gyroscope_resolution must be >= 0");
  require(timestamp_jitter >= 0, "timestamp_jitter must be >= 0");
}

ImuDecimator::ImuDecimator(double rate) : rate_(rate) {
  if (!(std::isfinite(rate) && rate > 0))
    throw std::invalid_argument("ImuDecimator: rate must be > 0 Hz (got " + std::to_string(rate) +
                                ")");
}

std::optional<limo::ImuSample> ImuDecimator::flush() {
  if (!open_ || count_ == 0) return std::nullopt;
  limo::ImuSample s;
  s.t = t_sum_ / count_;
  s.acc = acc_sum_ / count_;
  s.gyr = gyr_sum_ / count_;
  open_ = false;
  count_ = 0;
  t_sum_ = 0.0;
  acc_sum_.setZero();
  gyr_sum_.setZero();
  return s;
}

std::optional<limo::ImuSample> ImuDecimator::push(const limo::ImuSample& in) {
  // Interval k covers ((k-1)/rate, k/rate]; a tolerance of 1e-6 interval keeps stamps that lie
  // on a boundary (t = k/rate up to rounding, also after hours of simulated time) inside
  // interval k. Physics-rate inputs are never that close to a boundary otherwise.
  constexpr double kTolerance = 1e-6;
  const double x = in.t * rate_;
  const std::int64_t k = std::int64_t(std::ceil(x - kTolerance));
  std::optional<limo::ImuSample> done;
  if (open_ && k != interval_) done = flush();
  if (!open_) {
    open_ = true;
    interval_ = k;
  }
  ++count_;
  t_sum_ += in.t;
  acc_sum_ += in.acc;
  gyr_sum_ += in.gyr;
  const bool on_end = std::abs(x - double(k)) < kTolerance;
  if (on_end && !done) done = flush();
  return done;
}

ImuModel::ImuModel(const ImuConfig& config)
    : config_(config),
      decimator_((config.validate(), config.rate)),
      rng_(config.seed, config.stream) {
  for (int i = 0; i < 3; ++i)
    bias_acc_[i] = config_.noise.accelerometer_turn_on_bias * rng_.normal();
  for (int i = 0; i < 3; ++i) bias_gyr_[i] = config_.noise.gyroscope_turn_on_bias * rng_.normal();
}

std::optional<limo::ImuSample> ImuModel::push(double t, const Eigen::Vector3d& specific_force,
                                              const Eigen::Vector3d& angular_rate) {
  if (!std::isfinite(t) || !finite(specific_force) || !finite(angular_rate))
    throw std::invalid_argument("ImuModel::push: non-finite input at t = " + std::to_string(t));
  if (t <= last_input_t_)
    throw std::invalid_argument("ImuModel::push: time not increasing (t = " + std::to_string(t) +
                                " after " + std::to_string(last_input_t_) + ")");
  last_input_t_ = t;
  limo::ImuSample in;
  in.t = t;
  in.acc = specific_force;
  in.gyr = angular_rate;
  const auto averaged = decimator_.push(in);
  if (!averaged) return std::nullopt;
  return corrupt(*averaged);
}

limo::ImuSample ImuModel::corrupt(const limo::ImuSample& truth) {
  // Kalibr discrete-time model with dt = output interval: white noise sigma_d = sigma / sqrt(dt),
  // bias random walk b_k = b_{k-1} + sigma_b * sqrt(dt) * w_k.
  const double dt = 1.0 / config_.rate;
  const ImuNoise& n = config_.noise;
  const double sd_acc = n.accelerometer_noise_density / std::sqrt(dt);
  const double sd_gyr = n.gyroscope_noise_density / std::sqrt(dt);
  const double sb_acc = n.accelerometer_random_walk * std::sqrt(dt);
  const double sb_gyr = n.gyroscope_random_walk * std::sqrt(dt);
  limo::ImuSample out;
  Eigen::Vector3d w_acc, w_gyr;
  for (int i = 0; i < 3; ++i) {
    bias_acc_[i] += sb_acc * rng_.normal();
    bias_gyr_[i] += sb_gyr * rng_.normal();
    w_acc[i] = sd_acc * rng_.normal();
    w_gyr[i] = sd_gyr * rng_.normal();
  }
  out.acc = clip_and_quantise(truth.acc + bias_acc_ + w_acc, config_.accelerometer_range,
                              config_.accelerometer_resolution);
  out.gyr = clip_and_quantise(truth.gyr + bias_gyr_ + w_gyr, config_.gyroscope_range,
                              config_.gyroscope_resolution);
  out.t = truth.t;
  if (config_.timestamp_jitter > 0) {
    out.t += config_.timestamp_jitter * rng_.normal();
    // Stamps stay strictly increasing, as a driver would enforce.
    if (out.t <= last_output_t_) out.t = std::nextafter(last_output_t_, 1e300);
  }
  last_output_t_ = out.t;
  return out;
}

}  // namespace limo::sim::sensors
