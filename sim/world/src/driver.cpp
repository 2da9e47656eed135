#include "limo/sim/world/driver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace limo::sim::world {

namespace {
double wrap_angle(double a) {
  return std::atan2(std::sin(a), std::cos(a));
}
}  // namespace

Driver::Driver(const Track& track, const CarParams& car, DriverParams params,
               std::vector<Manoeuvre> manoeuvres)
    : track_(track), car_(car), params_(params), manoeuvres_(std::move(manoeuvres)) {
  for (std::size_t i = 0; i < manoeuvres_.size(); ++i) {
    const Manoeuvre& m = manoeuvres_[i];
    if (!std::isfinite(m.at) || m.at < 0.0 || std::isnan(m.duration) || m.duration < 0.0 ||
        !std::isfinite(m.value)) {
      throw std::invalid_argument("Manoeuvre " + std::to_string(i) +
                                  ": 'at' and 'value' must be finite, at >= 0, duration >= 0");
    }
  }
  manoeuvre_start_.assign(manoeuvres_.size(), std::nan(""));
  build_speed_profile();
}

CarCommand Driver::update(const World& world) {
  const CarState2d car = world.car_state();
  const double dt = last_t_ < 0 ? 0.0 : car.t - last_t_;
  last_t_ = car.t;

  // Where are we along the centreline (progress-aware projection)?
  const Polyline& line = track_.centreline();
  const PolylineProjection proj = initialised_ ? line.project_near(car.xy, diag_.s, 5.0, 25.0)
                                               : line.project_near(car.xy, 0.0, 5.0, 25.0);
  double ds = proj.s - diag_.s;
  if (track_.closed) ds -= line.length() * std::round(ds / line.length());
  if (initialised_) {
    s_progress_ += ds;
  } else {  // standing start just behind s = 0 of a loop counts as negative progress
    s_progress_ = proj.s;
    if (track_.closed && proj.s > 0.5 * line.length()) s_progress_ -= line.length();
  }
  initialised_ = true;
  diag_.s = proj.s;
  diag_.lateral_error = proj.lateral;
  diag_.distance += car.speed * dt;
  diag_.laps = track_.closed ? s_progress_ / line.length() : 0.0;

  // Speed target from the profile, a little ahead of the car.
  double target = profile_speed(proj.s);
  const double preview = params_.speed_preview * car.speed;
  for (double ds_ahead = 0.5; ds_ahead < preview; ds_ahead += 0.5) {
    target = std::min(target, profile_speed(proj.s + ds_ahead));
  }
  target = std::min(target, profile_speed(proj.s + preview));  // exact end: no steps in time
  if (!track_.closed && params_.brake_at_end && s_progress_ > line.length() - 1.0) target = 0.0;

  CarCommand cmd;
  cmd.steer = steer_pure_pursuit(car, proj.s);
  diag_.manoeuvre_active = apply_manoeuvres(car.t, cmd, target);
  diag_.target_speed = target;

  // Longitudinal PI unless a manoeuvre overrode throttle/brake.
  const bool overridden =
      cmd.throttle > 0.0 || cmd.brake > 0.0 || cmd.reverse || std::isnan(cmd.throttle);
  if (std::isnan(cmd.throttle)) {
    cmd.throttle = 0.0;  // coast
  } else if (!overridden) {
    longitudinal(car, target, dt, cmd);
  }
  return cmd;
}

double Driver::profile_speed(double s) const {
  const auto& pts = track_.centreline().points();
  const double len = track_.centreline().length();
  const double step = len / double(track_.centreline().num_segments());
  if (track_.closed) {
    s = std::fmod(s, len);
    if (s < 0) s += len;
  } else {
    s = std::clamp(s, 0.0, len);
  }
  const std::size_t i = std::min<std::size_t>(std::size_t(s / step), pts.size() - 1);
  const std::size_t j = track_.closed ? (i + 1) % pts.size() : std::min(i + 1, pts.size() - 1);
  const double w = std::clamp(s / step - double(i), 0.0, 1.0);
  return (1 - w) * profile_[i] + w * profile_[j];
}

void Driver::build_speed_profile() {
  // v = sqrt(a_lat / |kappa|), capped; then a backward pass for braking distance.
  const auto& kappa = track_.curvature();
  const std::size_t n = kappa.size();
  const double step = track_.centreline().length() / double(track_.centreline().num_segments());
  profile_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double k = std::abs(kappa[i]);
    profile_[i] = k > 1e-6 ? std::min(params_.max_speed, std::sqrt(params_.max_lateral_acc / k))
                           : params_.max_speed;
  }
  if (!track_.closed && params_.brake_at_end) profile_.back() = 0.0;  // stop at the end
  const int passes = track_.closed ? 2 : 1;
  for (int pass = 0; pass < passes; ++pass) {
    for (std::size_t k = n; k-- > 0;) {
      const std::size_t next = k + 1 < n ? k + 1 : (track_.closed ? 0 : k);
      const double reachable =
          std::sqrt(profile_[next] * profile_[next] + 2 * params_.max_long_dec * step);
      profile_[k] = std::min(profile_[k], reachable);
    }
  }
}

double Driver::steer_pure_pursuit(const CarState2d& car, double s) const {
  // Pure pursuit (Coulter 1992): delta = atan(2 L sin(alpha) / l_d), rear axle reference.
  const double ld = params_.lookahead_min + params_.lookahead_gain * car.speed;
  const Eigen::Vector2d target = track_.centreline().point_at(s + ld);
  const Eigen::Vector2d d = target - car.xy;
  const double alpha = wrap_angle(std::atan2(d.y(), d.x()) - car.yaw);
  const double dist = std::max(d.norm(), 1e-3);
  return std::clamp(std::atan(2.0 * car_.wheelbase * std::sin(alpha) / dist), -car_.max_steer,
                    car_.max_steer);
}

void Driver::longitudinal(const CarState2d& car, double target, double dt, CarCommand& cmd) {
  // PI on speed gives an acceleration demand, limited by what the friction circle leaves
  // after the current lateral acceleration (a_lat = v * yaw rate).
  const double err = target - car.speed;
  integral_ = std::clamp(integral_ + err * dt, -2.0, 2.0);
  if (target <= 0.0 && car.speed < 0.5) integral_ = 0.0;
  double a = params_.speed_kp * err + params_.speed_ki * integral_;
  const double a_lat = car.speed * car.yaw_rate;
  const double lat_max = params_.friction_margin * params_.max_lateral_acc;
  const double share = std::sqrt(std::max(0.0, 1.0 - (a_lat * a_lat) / (lat_max * lat_max)));
  a = std::clamp(a, -params_.friction_margin * params_.max_long_dec * std::max(share, 0.3),
                 params_.friction_margin * params_.max_long_acc * share);
  // Acceleration to pedal: force needed over the maximum drive / brake force.
  const double mass = car_.total_mass();
  const int driven = car_.rear_wheel_drive_only ? 2 : 4;
  const double f_drive = driven * car_.max_wheel_torque / car_.wheel_radius;
  const double f_brake = 4.0 * car_.max_brake_torque / car_.wheel_radius;
  cmd.throttle = a > 0 ? std::clamp(mass * a / f_drive, 0.0, 1.0) : 0.0;
  cmd.brake = a < 0 ? std::clamp(-mass * a / f_brake, 0.0, 1.0) : 0.0;
  if (target <= 0.0 && car.speed < 0.5) cmd.brake = 1.0;  // hold at standstill
}

bool Driver::apply_manoeuvres(double t, CarCommand& cmd, double& target_speed) {
  bool any = false, steer_set = false;
  for (std::size_t i = 0; i < manoeuvres_.size(); ++i) {
    const Manoeuvre& m = manoeuvres_[i];
    const double trig = m.trigger == Manoeuvre::Trigger::kTime ? t : diag_.distance;
    if (std::isnan(manoeuvre_start_[i]) && trig >= m.at) manoeuvre_start_[i] = t;
    if (std::isnan(manoeuvre_start_[i]) || t >= manoeuvre_start_[i] + m.duration) continue;
    any = true;
    switch (m.kind) {
      case Manoeuvre::Kind::kTargetSpeed:
        target_speed = std::min(target_speed, m.value);
        break;
      case Manoeuvre::Kind::kSteer:
        cmd.steer = m.value;
        steer_set = true;
        break;
      case Manoeuvre::Kind::kThrottle:
        cmd.throttle = std::clamp(m.value, 0.0, 1.0);
        cmd.brake = 0.0;
        break;
      case Manoeuvre::Kind::kBrake:
        cmd.brake = std::clamp(m.value, 0.0, 1.0);
        cmd.throttle = 0.0;
        break;
      case Manoeuvre::Kind::kYawImpulse:
        cmd.external_torque_body.z() += m.value;
        break;
      case Manoeuvre::Kind::kCoast:
        cmd.throttle = std::nan("");  // marker: no PI, no throttle
        cmd.brake = 0.0;
        cmd.steer = 0.0;
        break;
      case Manoeuvre::Kind::kReverse:
        // Pure pursuit steers for driving forwards; backwards the wheels stay straight
        // unless a steer manoeuvre (applied in list order) sets them.
        if (!steer_set) cmd.steer = 0.0;
        cmd.throttle = std::clamp(m.value, 0.0, 1.0);
        cmd.brake = 0.0;
        cmd.reverse = true;
        break;
    }
  }
  return any;
}

}  // namespace limo::sim::world
