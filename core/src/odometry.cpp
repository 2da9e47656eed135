#include "limo/odometry.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "limo/so3.hpp"
#include "limo/voxel_key.hpp"

namespace limo {

namespace {

void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("limo::Params: ") + field + " " + what);
}

bool finite(const Point& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(p.t);
}

}  // namespace

Odometry::Odometry(const Params& params, const SensorSetup& sensors)
    : params_(params),
      sensors_(sensors),
      accumulator_(params.accumulator),
      localizer_(params.localizer, params.imu),
      mapper_(params.mapper),
      fused_(params.fused_map),
      dynamic_(params.dynamic, sensors.lidar_sweep_period),
      monitor_(params.recovery) {
  if (!(sensors.lidar_sweep_period > 0.0) || !std::isfinite(sensors.lidar_sweep_period))
    throw std::invalid_argument("limo::SensorSetup: lidar_sweep_period must be > 0 s");
  if (!sensors.p_imu_lidar.allFinite() || !sensors.rotvec_imu_lidar.allFinite())
    throw std::invalid_argument("limo::SensorSetup: the extrinsic prior must be finite");
  require(params.odometry.final_dt > 0.0, "odometry.final_dt", "must be > 0 s");
  for (const auto& [until, dt] : params.odometry.dt_schedule) {
    require(dt > 0.0 && std::isfinite(until), "odometry.dt_schedule",
            "needs finite times and dt > 0");
  }
  require(params.accumulator.horizon >= 2.0 * sensors.lidar_sweep_period, "accumulator.horizon",
          "must hold at least two LiDAR rotations");
  require(params.preprocess.min_range >= 0.0 &&
              params.preprocess.max_range > params.preprocess.min_range,
          "preprocess.min_range/max_range", "must satisfy 0 <= min_range < max_range");
  require(params.imu.init_duration >= 0.0, "imu.init_duration", "must be >= 0 s");
  require(params.imu.bridge_rate > 0.0 && std::isfinite(params.imu.bridge_rate), "imu.bridge_rate",
          "must be > 0 Hz");
  require(params.imu.bridge_slices >= 1, "imu.bridge_slices", "must be >= 1");
  require(params.localizer.num_neighbours >= 3, "localizer.num_neighbours", "must be >= 3");
  require(params.localizer.max_iterations >= 1, "localizer.max_iterations", "must be >= 1");
  require(params.localizer.lidar_noise > 0.0, "localizer.lidar_noise", "must be > 0");
  require(params.preprocess.keep_every >= 1, "preprocess.keep_every", "must be >= 1");
  const RecoveryParams& rc = params.recovery;
  require(rc.baseline_updates >= 5, "recovery.baseline_updates", "must be >= 5");
  require(rc.residual_factor > 1.0, "recovery.residual_factor", "must be > 1");
  require(rc.residual_floor >= 0.0, "recovery.residual_floor", "must be >= 0 m");
  require(rc.min_matches >= 1 && rc.settle_updates >= 1, "recovery.min_matches/settle_updates",
          "must be >= 1");
  require(rc.suspect_updates >= 0, "recovery.suspect_updates", "must be >= 0 (0: off)");
  require(rc.vel_std > 0.0 && std::isfinite(rc.vel_std), "recovery.vel_std", "must be > 0 m/s");
  require(rc.settle_vel_std > 0.0, "recovery.settle_vel_std", "must be > 0 m/s");
  require(rc.pos_std >= 0.0 && rc.rot_std >= 0.0 && rc.lookback >= 0.0,
          "recovery.pos_std/rot_std/lookback", "must be >= 0");
  require(params.localizer.init_time_offset_std > 0.0 &&
              std::isfinite(params.localizer.init_time_offset_std),
          "localizer.init_time_offset_std", "must be > 0 s");
  require(params.localizer.time_offset_random_walk >= 0.0 &&
              std::isfinite(params.localizer.time_offset_random_walk),
          "localizer.time_offset_random_walk", "must be >= 0 s/sqrt(s)");
  if (!std::isfinite(sensors.lidar_time_offset) ||
      std::abs(sensors.lidar_time_offset) >= params.accumulator.horizon / 2)
    throw std::invalid_argument(
        "limo::SensorSetup: lidar_time_offset must be finite and below half the accumulator "
        "horizon in magnitude");
}

void Odometry::reject(std::uint64_t& counter, const char* reason) {
  ++counter;
  // Log the first occurrence, then at 10, 100, 1000, ...
  std::uint64_t c = counter;
  while (c % 10 == 0) c /= 10;
  if (logger_ && c == 1)
    logger_("limo: rejected input (" + std::string(reason) + "), " + std::to_string(counter) +
            " so far");
}

void Odometry::add(const ImuSample& s) {
  if (!std::isfinite(s.t) || !s.acc.allFinite() || !s.gyr.allFinite()) {
    return reject(counters_.imu_nonfinite, "IMU sample with NaN/inf");
  }
  if (have_imu_ && s.t <= t_last_imu_)
    return reject(counters_.imu_backwards, "IMU time not increasing");
  if (!have_imu_) t_first_imu_ = s.t;
  have_imu_ = true;
  t_last_imu_ = s.t;
  ++counters_.imu_accepted;
  accumulator_.add(s);
  if (!initialized_) {
    init_samples_.push_back(s);
    initialize_if_ready();
  }
}

void Odometry::add(std::span<const Point> points) {
  // Stamps are the LiDAR's; the checks against IMU times take the current offset off.
  const double offset = lidar_time_offset();
  const double r_min2 = params_.preprocess.min_range * params_.preprocess.min_range;
  const double r_max2 = params_.preprocess.max_range * params_.preprocess.max_range;
  for (const Point& p : points) {
    if (!finite(p)) {
      reject(counters_.points_nonfinite, "point with NaN/inf");
      continue;
    }
    if (!have_imu_ || p.t - offset < t_first_imu_) {
      reject(counters_.points_before_imu, "point before the first IMU sample");
      continue;
    }
    if (p.t < t_last_point_) {
      reject(counters_.points_backwards, "point time going backwards");
      continue;
    }
    const double r2 = p.xyz().squaredNorm();
    if (r2 < r_min2 || r2 > r_max2) {
      ++counters_.points_out_of_range;
      continue;
    }
    if (initialized_ && p.t - offset <= t_start_) {
      ++counters_.points_before_start;
      continue;
    }
    // Every n-th point counted from the start: what came before it (dropped at start-up) does
    // not shift which points are kept, so a log that begins elsewhere keeps the same ones.
    if (initialized_ && keep_counter_++ % std::uint64_t(params_.preprocess.keep_every) != 0) {
      ++counters_.points_not_kept;
      continue;
    }
    t_last_point_ = p.t;
    ++counters_.points_accepted;
    accumulator_.add(p);
  }
}

void Odometry::initialize_if_ready() {
  if (init_samples_.back().t - t_first_imu_ < params_.imu.init_duration) return;
  // Start-up: gravity and gyro bias from the static samples (no orientation input).
  Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
  T_imu_lidar.linear() = so3::exp(sensors_.rotvec_imu_lidar);
  T_imu_lidar.translation() = sensors_.p_imu_lidar;
  localizer_.initialize(init_samples_, T_imu_lidar, sensors_.lidar_time_offset);
  init_samples_.clear();
  init_samples_.shrink_to_fit();
  t_start_ = t_last_ = t_mapped_ = t_last_update_ = realtime_next_ = localizer_.state().t;
  stamp_localized_ = stamp_mapped_ = t_start_ + lidar_time_offset();
  counters_.points_before_start += accumulator_.num_points(-1e300, stamp_localized_);
  State x0 = localizer_.state();
  x0.corrected = true;
  accumulator_.add(x0);
  initialized_ = true;
}

double Odometry::dt_at(double t) const {
  if (params_.odometry.slice_per_rotation) return sensors_.lidar_sweep_period;
  for (const auto& [until, dt] : params_.odometry.dt_schedule) {
    if (t - t_start_ < until) return dt;
  }
  return params_.odometry.final_dt;
}

std::optional<Odometry::Slice> Odometry::next_slice() const {
  const double dt = dt_at(t_last_);
  const double t_end = std::max(t_last_ + dt, realtime_next_);
  // Both streams must have reached t_end, unless one is so far behind that it counts as lost.
  const double imu = accumulator_.newest_imu_time();
  const double pts = accumulator_.newest_point_time() - lidar_time_offset();
  const double wait = params_.odometry.max_wait;
  const bool imu_ok = imu >= t_end || pts >= t_end + wait;
  const bool pts_ok = pts >= t_end || imu >= t_end + wait;
  if (!imu_ok || !pts_ok) return std::nullopt;
  return Slice{t_last_, std::max(t_last_, t_end - dt), t_end};
}

std::vector<State> Odometry::step() {
  std::vector<State> out;
  while (initialized_) {
    // 1. The next slice (t - Δt, t]; the real-time rule may have moved t forward.
    const std::optional<Slice> slice = next_slice();
    if (!slice) break;
    const auto clock_start = std::chrono::steady_clock::now();
    auto lap_start = clock_start;
    const auto lap = [&lap_start](double& stage_seconds) {
      const auto now = std::chrono::steady_clock::now();
      stage_seconds += std::chrono::duration<double>(now - lap_start).count();
      lap_start = now;
    };
    StageSeconds& stage = diagnostics_.stage_s;
    // 2. Predict: IMU propagation from the last corrected state to t (IMU-rate states).
    std::vector<ImuSample> imu = accumulator_.imu_covering(slice->t_begin, slice->t_end);
    std::optional<std::vector<ImuSample>> bridge = lidar_bridge(*slice, imu);
    if (bridge) imu = std::move(*bridge);  // the IMU is lost: the LiDAR's motion instead
    std::vector<State> states{localizer_.state()};
    const std::vector<State> propagated = localizer_.predict(imu, slice->t_end, bridge.has_value());
    states.insert(states.end(), propagated.begin(), propagated.end());
    lap(stage.predict);
    // 3. Compensate: deskew the slice's points to t with those states, then downsample.
    const Compensator::Deskewed deskewed = compensate(*slice, states, imu);
    // 4. Localize: correct the state against the map (once the first rotation built it).
    lap(stage.compensate);
    LocalizerResult result;
    if (!mapper_.empty() && !deskewed.points.empty()) {
      if (dynamic_.active()) {  // the mask: points in cells of recent dynamic points go
        const Compensator::Deskewed kept = unmasked(deskewed, states.back());
        result = localizer_.update(kept.points, mapper_, kept.velocities);
      } else {
        result = localizer_.update(deskewed.points, mapper_, deskewed.velocities);
      }
    }
    // 4b. Watch: a saturated IMU or a registration gone bad resets the filter (recovery.hpp).
    const bool disturbed = watch(*slice, result);
    lap(stage.localize);
    // 5. Accumulate: spread the correction over the slice's states and store them.
    State corrected = localizer_.state();
    corrected.corrected = result.updated;
    if (params_.imu.bridge_with_lidar) {  // the LiDAR bridge's motion (lidar_bridge)
      corrected_.push_back(corrected);
      while (int(corrected_.size()) > params_.imu.bridge_slices + 1) corrected_.pop_front();
    }
    if (params_.dynamic.mode == DynamicParams::Mode::kDetect) observe_slice(corrected);
    const std::vector<State> slice_states =
        spread_correction(propagated, corrected, slice->t_begin);
    for (const State& x : slice_states) accumulator_.add(x);
    // 6. Map: keep doubtful slices out, then map what is due (offline: ended rotations).
    const bool trust = trusted(result, slice->t_end) && !disturbed;
    if (!trust) unmappable_.emplace_back(slice->t_begin, slice->t_end);
    if (result.updated) t_last_update_ = slice->t_end;
    t_last_ = slice->t_end;
    lap(stage.other);
    map_ended_rotations();
    lap(stage.map);
    // 7. Output and book-keeping (diagnostics, memory, real-time budget).
    if (params_.odometry.output_imu_rate) {
      out.insert(out.end(), slice_states.begin(), slice_states.end());
    } else {
      out.push_back(slice_states.back());
    }
    record(*slice, result, trust, std::chrono::steady_clock::now() - clock_start);
    lap(stage.other);
  }
  return out;
}

bool Odometry::trusted(const LocalizerResult& r, double t_slice_end) const {
  if (mapper_.empty()) return true;  // the first rotation builds the map
  if (!r.updated) {
    // Nothing matched: no evidence either way. A long starvation maps the prediction.
    const double after = params_.odometry.map_unmatched_after;
    return after >= 0.0 && t_slice_end - t_last_update_ >= after;
  }
  const bool diverged = !r.converged && r.residual_rms > params_.localizer.max_rms_reliable;
  const bool degenerate = r.degenerate_directions > 0 && !params_.odometry.map_degenerate;
  return !diverged && !degenerate;
}

std::optional<std::vector<ImuSample>> Odometry::lidar_bridge(const Slice& slice,
                                                             std::span<const ImuSample> imu) const {
  const ImuParams& p = params_.imu;
  if (!p.bridge_with_lidar || int(corrected_.size()) < p.bridge_slices + 1) return std::nullopt;
  // The gap: from the last sample at or before the slice's start to the first after it.
  double before = -std::numeric_limits<double>::infinity();
  double after = std::numeric_limits<double>::infinity();
  for (const ImuSample& s : imu) {
    if (s.t <= slice.t_begin) before = s.t;
    if (s.t > slice.t_begin) {
      after = s.t;
      break;
    }
  }
  if (after - before <= p.max_gap) return std::nullopt;
  // The motion of the last slices, from two corrected states: the body angular rate, and a
  // constant world velocity (specific force -g, which a yaw turn leaves unchanged in the
  // body). The velocity change of the corrected states as the acceleration fed back on
  // itself through the prediction and diverged on every run tried.
  const State& a = corrected_.front();
  const State& b = corrected_.back();
  const double dt = b.t - a.t;
  if (!(dt > 0.0)) return std::nullopt;
  const Eigen::Matrix3d Ra = a.q_world_imu.toRotationMatrix();
  const Eigen::Matrix3d Rb = b.q_world_imu.toRotationMatrix();
  ImuSample u;
  u.gyr = so3::log(Ra.transpose() * Rb) / dt + b.bias_gyr;
  u.acc = -(Rb.transpose() * b.gravity) + b.bias_acc;
  // Real samples inside the slice are kept; the bridge fills the gap's part of it.
  std::vector<ImuSample> out;
  const double h = 1.0 / p.bridge_rate;
  const double from = std::max(slice.t_begin, before), to = std::min(slice.t_end, after);
  for (const ImuSample& s : imu) {
    if (s.t < from) out.push_back(s);
  }
  for (double t = from; t < to; t += h) {
    u.t = t;
    out.push_back(u);
  }
  u.t = to;
  out.push_back(u);
  for (const ImuSample& s : imu) {
    if (s.t > to) out.push_back(s);
  }
  return out;
}

bool Odometry::watch(const Slice& slice, const LocalizerResult& result) {
  const bool saturated = localizer_.saturated_steps() > saturated_seen_;
  saturated_seen_ = localizer_.saturated_steps();
  const double velocity_std =
      std::sqrt(std::max(0.0, localizer_.covariance().diagonal().segment<3>(kVel).maxCoeff()));
  const DivergenceMonitor::Verdict v =
      monitor_.observe(slice.t_end, slice.t_end - slice.t_begin, saturated, result, velocity_std);
  const RecoveryParams& rc = params_.recovery;
  if (v.reset) {
    // Biases from before the onset (the newest healthy ones at least `lookback` before it).
    State x = localizer_.state();
    Covariance P = localizer_.covariance();
    const double before = monitor_.onset() - rc.lookback;
    Eigen::Vector3d bg = x.bias_gyr, ba = x.bias_acc;
    Eigen::Matrix<double, 6, 6> Pb = P.block<6, 6>(kBiasGyr, kBiasGyr);
    for (auto it = biases_.rbegin(); it != biases_.rend(); ++it) {
      bg = it->gyr, ba = it->acc, Pb = it->P;
      if (it->t <= before) break;
    }
    reset_for_recovery(x, P, rc, bg, ba, Pb);
    localizer_.reset(x, P);
  } else if (!v.disturbed && rc.enabled) {
    const State& x = localizer_.state();
    biases_.push_back({slice.t_end, x.bias_gyr, x.bias_acc,
                       localizer_.covariance().block<6, 6>(kBiasGyr, kBiasGyr)});
    while (!biases_.empty() && biases_.front().t < slice.t_end - rc.lookback - 1.0) {
      biases_.pop_front();
    }
  }
  if (v.onset) keep_out_of_map(monitor_.onset() - rc.lookback, slice.t_begin);
  diagnostics_.recovery = monitor_.counters();
  return v.disturbed;
}

void Odometry::keep_out_of_map(double t0, double t1) {
  t0 = std::max(t0, t_mapped_);
  if (t1 <= t0) return;
  while (!unmappable_.empty() && unmappable_.back().second >= t0) {
    t0 = std::min(t0, unmappable_.back().first);
    t1 = std::max(t1, unmappable_.back().second);
    unmappable_.pop_back();
  }
  unmappable_.emplace_back(t0, t1);
}

void Odometry::record(const Slice& slice, const LocalizerResult& result, bool trust,
                      std::chrono::steady_clock::duration elapsed) {
  counters_.imu_saturated_steps = std::uint64_t(localizer_.saturated_steps());
  counters_.imu_gap_steps = std::uint64_t(localizer_.gap_steps());
  ++diagnostics_.slices;
  diagnostics_.updates += result.updated;
  diagnostics_.updates_skipped += !result.updated;
  diagnostics_.updates_degenerate += result.degenerate_directions > 0;
  diagnostics_.updates_unreliable += !trust;
  diagnostics_.points_localized += std::uint64_t(result.points);
  diagnostics_.neighbour_searches += std::uint64_t(result.neighbour_searches);
  diagnostics_.iterations += std::uint64_t(result.iterations);
  if (result.updated) diagnostics_.last_update = result;
  diagnostics_.lidar_time_offset = lidar_time_offset();
  diagnostics_.lidar_time_offset_std = std::sqrt(localizer_.covariance()(kTimeOffset, kTimeOffset));
  // Bounded memory: data older than the horizon before the last mapped rotation goes (its
  // points by their stamps, the earlier of the two clocks).
  accumulator_.release(std::min(t_mapped_, stamp_mapped_));
  while (!unmappable_.empty() &&
         unmappable_.front().second < t_mapped_ - sensors_.lidar_sweep_period) {
    unmappable_.pop_front();
  }
  const double seconds = std::chrono::duration<double>(elapsed).count() *
                         (params_.odometry.realtime ? params_.odometry.cpu_time_scale : 1.0);
  diagnostics_.last_slice_ms = 1e3 * seconds;
  diagnostics_.max_slice_ms = std::max(diagnostics_.max_slice_ms, 1e3 * seconds);
  diagnostics_.total_processing_s += seconds;
  if (params_.odometry.realtime && seconds > slice.t_end - slice.t_points) {
    // Real-time rule (seed §5.1.1): the next update takes the latest (t - Δt, t], the
    // points in between are dropped (counted when that slice is processed).
    realtime_next_ = slice.t_end + seconds;
    ++diagnostics_.slices_realtime_late;
  }
}

std::optional<State> Odometry::latest_state() const {
  if (!initialized_) return std::nullopt;
  Localizer copy = localizer_;
  const std::vector<ImuSample> imu =
      accumulator_.imu_covering(t_last_, accumulator_.newest_imu_time());
  const double t = std::max(t_last_, accumulator_.newest_imu_time());
  std::vector<State> states = copy.predict(imu, t);
  return states.empty() ? copy.state() : states.back();
}

Compensator::Deskewed Odometry::compensate(const Slice& slice, std::span<const State> states,
                                           std::span<const ImuSample> imu) {
  // The points the real-time rule skipped are counted, then the slice's are taken.
  if (slice.t_points > slice.t_begin) {
    counters_.points_dropped_realtime += take_points(stamp_localized_, slice.t_points).size();
  }
  const std::vector<Point> points = take_points(stamp_localized_, slice.t_end);
  Compensator::Deskewed all;
  if (params_.localizer.estimate_time_offset) {
    all = compensator_.deskew_with_velocities(points, states, imu, slice.t_end);
  } else {
    all.points = compensator_.deskew(points, states, imu, slice.t_end);
  }
  if (params_.dynamic.mode == DynamicParams::Mode::kDetect) {
    slice_raw_ = points;
    slice_deskewed_ = all.points;
  }
  Compensator::Deskewed kept;
  const std::vector<std::size_t> keep = downsample(all.points);
  kept.points.reserve(keep.size());
  for (const std::size_t i : keep) kept.points.push_back(all.points[i]);
  if (!all.velocities.empty()) {
    kept.velocities.reserve(keep.size());
    for (const std::size_t i : keep) kept.velocities.push_back(all.velocities[i]);
  }
  return kept;
}

Compensator::Deskewed Odometry::unmasked(const Compensator::Deskewed& slice,
                                         const State& predicted) {
  const Eigen::Isometry3d T = predicted.T_world_imu() * predicted.T_imu_lidar();
  Compensator::Deskewed kept;
  kept.points.reserve(slice.points.size());
  for (std::size_t i = 0; i < slice.points.size(); ++i) {
    if (dynamic_.masked(T * slice.points[i], predicted.t)) continue;
    kept.points.push_back(slice.points[i]);
    if (!slice.velocities.empty()) kept.velocities.push_back(slice.velocities[i]);
  }
  dynamic_.count_masked(slice.points.size() - kept.points.size());
  return kept;
}

void Odometry::observe_slice(const State& corrected) {
  const Eigen::Isometry3d T = corrected.T_world_imu() * corrected.T_imu_lidar();
  std::vector<Eigen::Vector3d> world;
  world.reserve(slice_deskewed_.size());
  for (const Eigen::Vector3d& p : slice_deskewed_) world.push_back(T * p);
  dynamic_.observe(slice_raw_, world, T, corrected.t);
  slice_raw_.clear();
  slice_deskewed_.clear();
}

std::vector<Point> Odometry::take_points(double& stamp_cursor, double t) const {
  const double offset = lidar_time_offset();
  const double stamp_end = t + offset;
  if (stamp_end <= stamp_cursor) return {};
  std::vector<Point> points = accumulator_.points(stamp_cursor, stamp_end);
  for (Point& p : points) p.t -= offset;
  stamp_cursor = stamp_end;
  return points;
}

std::vector<std::size_t> Odometry::downsample(const std::vector<Eigen::Vector3d>& points) const {
  const double v = params_.preprocess.voxel;
  std::vector<std::size_t> out;
  if (v <= 0.0) {
    out.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) out[i] = i;
  } else {
    // First point per voxel (deterministic, keeps time order), by an open-addressing set of
    // the packed voxel keys sized to at most half full.
    constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
    std::size_t capacity = 16;
    while (capacity < 2 * points.size()) capacity *= 2;
    std::vector<std::uint64_t> table(capacity, kEmpty);
    out.reserve(points.size());
    for (std::size_t k = 0; k < points.size(); ++k) {
      const std::uint64_t key = pack_voxel_wrapped(voxel_of(points[k], v));
      std::size_t i = std::size_t((key * 0x9E3779B97F4A7C15ull) >> 32) & (capacity - 1);
      while (table[i] != kEmpty && table[i] != key) i = (i + 1) & (capacity - 1);
      if (table[i] == key) continue;
      table[i] = key;
      out.push_back(k);
    }
  }
  const std::size_t max_points = std::size_t(std::max(0, params_.preprocess.max_points));
  if (max_points == 0 || out.size() <= max_points) return out;
  std::vector<std::size_t> even;  // evenly spread over the slice (time order)
  even.reserve(max_points);
  for (std::size_t i = 0; i < max_points; ++i) even.push_back(out[i * out.size() / max_points]);
  return even;
}

std::vector<State> Odometry::spread_correction(std::vector<State> propagated,
                                               const State& corrected, double t_begin) const {
  if (propagated.empty()) return {corrected};
  // The correction found at t grows linearly over the slice, so that the states used to
  // map these points agree with the corrected ones at both ends.
  ErrorState delta = boxminus(corrected, propagated.back());
  delta.segment<kStateDim - kVel - 3>(kVel + 3).setZero();  // only pose and velocity
  const double span = corrected.t - t_begin;
  for (State& x : propagated) {
    const double alpha = span > 0.0 ? (x.t - t_begin) / span : 1.0;
    const bool last = &x == &propagated.back();
    x = last ? corrected : boxplus(x, alpha * delta);
  }
  return propagated;
}

void Odometry::map_ended_rotations() {
  const double period = sensors_.lidar_sweep_period;
  if (!params_.mapper.offline && !mapper_.empty()) {
    // Online mapping (for comparison): every slice right after its update.
    map_interval(t_mapped_, t_last_);
    t_mapped_ = t_last_;
    return;
  }
  // Map offline (seed §5.1.2): points once a whole rotation has passed since them, so that
  // their rotation has ended and its states are corrected. The first rotation builds the
  // map at once; after it, each slice maps the slice one rotation back, which spreads the
  // re-deskewing and the inserts evenly instead of one whole rotation every period.
  if (mapper_.empty()) {
    if (t_mapped_ + period > t_last_) return;
    map_interval(t_mapped_, t_mapped_ + period);
    t_mapped_ += period;
  } else if (t_last_ - period > t_mapped_) {
    map_interval(t_mapped_, t_last_ - period);
    t_mapped_ = t_last_ - period;
  }
  diagnostics_.rotations_mapped = std::uint64_t((t_mapped_ - t_start_) / period + 1e-9);
}

void Odometry::map_interval(double t1, double t2) {
  const std::vector<Point> points = take_points(stamp_mapped_, t2);
  if (points.empty()) return;
  // With a changed offset estimate the first points may lie a little before t1.
  const double t_first = std::min(t1, points.front().t);
  const std::optional<State> first = accumulator_.state_at_or_before(t_first);
  if (!first) return;
  std::vector<State> states{*first};
  for (const State& x : accumulator_.states(t_first, t2)) states.push_back(x);
  const std::vector<ImuSample> imu = accumulator_.imu_covering(t_first, t2);
  // Re-deskew with the corrected states, leaving out the slices that are not trusted (points
  // and slices are both in time order, the slices disjoint: one forward walk).
  std::vector<Point> keep;
  keep.reserve(points.size());
  auto doubtful = unmappable_.begin();
  for (const Point& p : points) {
    while (doubtful != unmappable_.end() && doubtful->second <= p.t - 1e-12) ++doubtful;
    const bool in_doubtful = doubtful != unmappable_.end() && doubtful->first < p.t;
    if (!in_doubtful) keep.push_back(p);
  }
  std::vector<Eigen::Vector3d> world = compensator_.to_world(keep, states, imu);
  // Processing before mapping (seed §5.1.2): the dynamic points stay out of both maps.
  const std::vector<bool> dynamic = dynamic_.classify(keep, world);
  if (dynamic_.active()) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < keep.size(); ++i) {
      if (dynamic[i]) continue;
      keep[n] = keep[i];
      world[n] = world[i];
      ++n;
    }
    keep.resize(n);
    world.resize(n);
  }
  diagnostics_.points_mapped += keep.size();
  for (const Point& p : keep) diagnostics_.points_mapped_labelled += p.label == kLabelMoving;
  diagnostics_.dynamic = dynamic_.counters();
  mapper_.add(world, states.back().p_world_imu);
  if (params_.fused_map.enabled) fused_.add(keep, world);  // the map as a product
}

}  // namespace limo
