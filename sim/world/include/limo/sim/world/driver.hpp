// A driver for the World: pure-pursuit lateral control along the centreline, a speed
// profile from curvature and a lateral-acceleration limit, longitudinal PI control, and
// scripted manoeuvres (plain structs; parsing them from YAML is the harness' job).
#pragma once

#include <limits>
#include <vector>

#include "limo/sim/world/track.hpp"
#include "limo/sim/world/world.hpp"

namespace limo::sim::world {

struct DriverParams {
  double lookahead_min = 3.0;    ///< m, pure-pursuit lookahead at standstill
  double lookahead_gain = 0.30;  ///< s, lookahead grows by gain * speed
  double max_speed = 25.0;       ///< m/s, cap of the speed profile
  double max_lateral_acc = 8.0;  ///< m/s^2, speed profile: v = sqrt(a_lat / |curvature|)
  double max_long_acc = 8.0;     ///< m/s^2, speed profile acceleration limit
  double max_long_dec = 9.0;     ///< m/s^2, speed profile braking limit
  double speed_kp = 4.0;         ///< 1/s, commanded acceleration per speed error
  double speed_ki = 0.5;         ///< 1/s^2, integral gain
  double speed_preview = 0.6;    ///< s, target = min of the profile over the next preview * v
  double friction_margin = 1.0;  ///< -, scales the assumed friction circle (max_long_acc and
                                 ///< max_lateral_acc) used to limit acceleration in corners
  bool brake_at_end = true;      ///< open tracks: stop after the end of the centreline
};

/// One scripted action, active from its trigger for `duration` (or forever).
struct Manoeuvre {
  enum class Trigger { kTime, kDistance };  ///< time since start (s) or distance driven (m)
  enum class Kind {
    kTargetSpeed,  ///< cap the target speed at `value` (m/s), on top of the curvature profile
    kSteer,        ///< override steer with `value` (rad)
    kThrottle,     ///< override throttle with `value` (0..1), brake released
    kBrake,        ///< override brake with `value` (0..1), throttle released
    kYawImpulse,   ///< external yaw torque `value` (N m) on the chassis
    kCoast,        ///< throttle and brake 0, steering straight ahead
    kReverse,      ///< reverse gear, throttle `value` (0..1), brake released, steering straight
                   ///< ahead unless a steer manoeuvre sets it (backing out of a barrier)
  };
  Trigger trigger = Trigger::kTime;
  double at = 0.0;                                            ///< s or m, when it starts
  double duration = std::numeric_limits<double>::infinity();  ///< s, how long it lasts
  Kind kind = Kind::kTargetSpeed;
  double value = 0.0;  ///< see Kind
};

/// What the driver did at the last update (for logs and tests).
struct DriverDiagnostics {
  double s = 0.0;              ///< m, centreline arc length of the car's projection
  double lateral_error = 0.0;  ///< m, signed offset from the centreline (> 0 left)
  double target_speed = 0.0;   ///< m/s
  double distance = 0.0;       ///< m, driven so far (integrated speed)
  double laps = 0.0;           ///< -, completed fraction of laps (closed tracks)
  bool manoeuvre_active = false;
};

class Driver {
 public:
  Driver(const Track& track, const CarParams& car, DriverParams params = {},
         std::vector<Manoeuvre> manoeuvres = {});

  /// Computes the command for the world's current state (call once per step or slower).
  CarCommand update(const World& world);
  const DriverDiagnostics& diagnostics() const { return diag_; }
  /// Speed profile value (m/s) at centreline arc length s.
  double profile_speed(double s) const;

 private:
  void build_speed_profile();
  double steer_pure_pursuit(const CarState2d& car, double s) const;
  void longitudinal(const CarState2d& car, double target, double dt, CarCommand& cmd);
  bool apply_manoeuvres(double t, CarCommand& cmd, double& target_speed);

  const Track& track_;
  CarParams car_;
  DriverParams params_;
  std::vector<Manoeuvre> manoeuvres_;
  std::vector<double> manoeuvre_start_;  ///< s, activation time per manoeuvre (NaN = not yet)
  std::vector<double> profile_;          ///< m/s at each centreline point
  DriverDiagnostics diag_;
  double integral_ = 0.0;
  double last_t_ = -1.0;
  double s_progress_ = 0.0;  ///< unwrapped arc length (laps * length + s)
  bool initialised_ = false;
};

}  // namespace limo::sim::world
