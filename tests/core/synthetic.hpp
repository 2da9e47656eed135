// Test-only synthetic world: exact trajectories (second-order forward differentiation, so
// velocity, acceleration and angular rate are the analytic derivatives), exact IMU
// readings from them, an analytic ray caster (room, boxes, vertical cylinders) and a
// spinning LiDAR whose every ray is cast from the pose at its own firing time.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "limo/types.hpp"

namespace limo::synthetic {

/// Truncated Taylor number a + a' e + a'' e^2/2: exact first and second derivatives.
struct Jet {
  double v = 0, d = 0, dd = 0;
  Jet() = default;
  Jet(double value) : v(value) {}  // NOLINT: constants promote implicitly
  Jet(double value, double d1, double d2) : v(value), d(d1), dd(d2) {}
  static Jet variable(double t) { return {t, 1.0, 0.0}; }
};
inline Jet operator+(Jet a, Jet b) {
  return {a.v + b.v, a.d + b.d, a.dd + b.dd};
}
inline Jet operator-(Jet a, Jet b) {
  return {a.v - b.v, a.d - b.d, a.dd - b.dd};
}
inline Jet operator-(Jet a) {
  return {-a.v, -a.d, -a.dd};
}
inline Jet operator*(Jet a, Jet b) {
  return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2 * a.d * b.d + a.v * b.dd};
}
inline Jet sin(Jet a) {
  return {std::sin(a.v), std::cos(a.v) * a.d, std::cos(a.v) * a.dd - std::sin(a.v) * a.d * a.d};
}
inline Jet cos(Jet a) {
  return {std::cos(a.v), -std::sin(a.v) * a.d, -std::sin(a.v) * a.dd - std::cos(a.v) * a.d * a.d};
}

/// Ground truth at one instant.
struct TruthSample {
  Eigen::Vector3d p, v, a;  // world: position, velocity, acceleration of B
  Eigen::Matrix3d R;        // rotation of B in W
  Eigen::Vector3d w_body;   // angular rate of B in B
  Eigen::Isometry3d T() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
  }
};

/// A trajectory given as position(t) and ZYX Euler angles(t), written on Jets.
struct Trajectory {
  std::function<void(Jet t, Jet p[3], Jet rpy[3])> f;

  TruthSample at(double time) const {
    Jet p[3], e[3];
    f(Jet::variable(time), p, e);
    TruthSample s;
    s.p = {p[0].v, p[1].v, p[2].v};
    s.v = {p[0].d, p[1].d, p[2].d};
    s.a = {p[0].dd, p[1].dd, p[2].dd};
    // R = Rz(yaw) Ry(pitch) Rx(roll), entries as Jets for R-dot.
    const Jet cr = cos(e[0]), sr = sin(e[0]), cp = cos(e[1]), sp = sin(e[1]), cy = cos(e[2]),
              sy = sin(e[2]);
    const Jet R[3][3] = {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
                         {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
                         {-sp, cp * sr, cp * cr}};
    Eigen::Matrix3d Rv, Rd;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        Rv(i, j) = R[i][j].v;
        Rd(i, j) = R[i][j].d;
      }
    const Eigen::Matrix3d W = Rv.transpose() * Rd;  // skew(w_body)
    s.R = Rv;
    s.w_body = {0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1))};
    return s;
  }
};

inline constexpr double kGravity = 9.81;

/// The filter state that is the truth at t: pose and velocity of B, gravity, extrinsic T_il
/// (biases zero, as the exact IMU streams have none).
inline State true_state(const Trajectory& traj, double t, const Eigen::Isometry3d& T_il) {
  const TruthSample g = traj.at(t);
  State x;
  x.t = t;
  x.q_world_imu = Eigen::Quaterniond(g.R);
  x.p_world_imu = g.p;
  x.v_world = g.v;
  x.gravity = Eigen::Vector3d(0, 0, -kGravity);
  x.q_imu_lidar = Eigen::Quaterniond(T_il.linear());
  x.p_imu_lidar = T_il.translation();
  return x;
}

/// Exact IMU readings (specific force and rate in B) at `rate_hz`, optionally noisy.
inline std::vector<ImuSample> imu_stream(const Trajectory& traj, double t0, double t1,
                                         double rate_hz, double acc_sigma = 0.0,
                                         double gyr_sigma = 0.0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<ImuSample> out;
  const int count = int(std::floor((t1 - t0) * rate_hz + 1e-9));
  for (int i = 0; i <= count; ++i) {
    const double t = t0 + i / rate_hz;
    const TruthSample s = traj.at(t);
    ImuSample u;
    u.t = t;
    u.acc = s.R.transpose() * (s.a - Eigen::Vector3d(0, 0, -kGravity));
    u.gyr = s.w_body;
    if (acc_sigma > 0) u.acc += acc_sigma * Eigen::Vector3d(n(rng), n(rng), n(rng));
    if (gyr_sigma > 0) u.gyr += gyr_sigma * Eigen::Vector3d(n(rng), n(rng), n(rng));
    out.push_back(u);
  }
  return out;
}

/// Analytic scene: the inside of a room, solid axis-aligned boxes, vertical cylinders.
struct Scene {
  Eigen::AlignedBox3d room;
  std::vector<Eigen::AlignedBox3d> boxes;
  struct Cylinder {
    double x, y, r, z0, z1;
  };
  std::vector<Cylinder> cylinders;

  /// Distance along the unit ray to the first surface, if any.
  std::optional<double> cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                             double max_range) const {
    double best = std::numeric_limits<double>::infinity();
    // Room from inside: the exit distance through the nearest wall.
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-12) continue;
      const double bound = d[k] > 0 ? room.max()[k] : room.min()[k];
      const double t = (bound - o[k]) / d[k];
      if (t > 0) best = std::min(best, t);
    }
    for (const auto& b : boxes) {  // slabs
      double tn = -std::numeric_limits<double>::infinity(),
             tf = std::numeric_limits<double>::infinity();
      bool miss = false;
      for (int k = 0; k < 3 && !miss; ++k) {
        if (std::abs(d[k]) < 1e-12) {
          miss = o[k] < b.min()[k] || o[k] > b.max()[k];
          continue;
        }
        double ta = (b.min()[k] - o[k]) / d[k], tb = (b.max()[k] - o[k]) / d[k];
        if (ta > tb) std::swap(ta, tb);
        tn = std::max(tn, ta);
        tf = std::min(tf, tb);
      }
      if (!miss && tn <= tf && tn > 0) best = std::min(best, tn);
    }
    for (const auto& c : cylinders) {  // side surface only
      const double ox = o.x() - c.x, oy = o.y() - c.y;
      const double A = d.x() * d.x() + d.y() * d.y();
      if (A < 1e-12) continue;
      const double B = 2 * (ox * d.x() + oy * d.y()), C = ox * ox + oy * oy - c.r * c.r;
      const double disc = B * B - 4 * A * C;
      if (disc < 0) continue;
      const double t = (-B - std::sqrt(disc)) / (2 * A);
      if (t <= 0) continue;
      const double z = o.z() + t * d.z();
      if (z >= c.z0 && z <= c.z1) best = std::min(best, t);
    }
    if (best <= max_range) return best;
    return std::nullopt;
  }
};

/// A spinning multi-beam LiDAR: `columns` azimuth steps per rotation, each beam fired at
/// its own time (column time + beam * beam_dt), cast from the pose at that time.
struct SpinningLidar {
  int beams = 32;
  double min_elevation = -25.0 * M_PI / 180.0;  // rad
  double max_elevation = 15.0 * M_PI / 180.0;   // rad
  int columns = 360;
  double rate_hz = 10.0;
  double beam_dt = 1.5e-6;  // s
  double max_range = 100.0;
  double range_sigma = 0.0;
  unsigned seed = 3;

  /// Points whose column time lies in (t0, t1], in the LiDAR frame.
  std::vector<Point> scan(const Scene& scene, const Trajectory& traj,
                          const Eigen::Isometry3d& T_imu_lidar, double t0, double t1) const {
    std::vector<Point> out;
    const double col_dt = 1.0 / (rate_hz * columns);
    const long first = long(std::floor(t0 / col_dt)) + 1;
    const long last = long(std::floor(t1 / col_dt + 1e-9));
    for (long c = first; c <= last; ++c) {
      const double tc = c * col_dt;
      const double az = 2 * M_PI * double(((c % columns) + columns) % columns) / columns;
      std::mt19937 rng(seed * 1000003u + unsigned(c));
      std::normal_distribution<double> noise(0.0, 1.0);
      for (int b = 0; b < beams; ++b) {
        const double t = tc + b * beam_dt;
        const double el = min_elevation + (max_elevation - min_elevation) * b / (beams - 1);
        const Eigen::Vector3d dir_l(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                    std::sin(el));
        const Eigen::Isometry3d T_wl = traj.at(t).T() * T_imu_lidar;
        const auto range = scene.cast(T_wl.translation(), T_wl.linear() * dir_l, max_range);
        if (!range) continue;
        const double r = *range + (range_sigma > 0 ? range_sigma * noise(rng) : 0.0);
        const Eigen::Vector3d p = r * dir_l;
        Point pt;
        pt.x = float(p.x());
        pt.y = float(p.y());
        pt.z = float(p.z());
        pt.t = t;
        pt.ring = std::uint16_t(b);
        out.push_back(pt);
      }
    }
    return out;
  }
};

/// Smooth step integral: g(x) = x^3 - x^4/2 on [0,1] (so g' = 3x^2 - 2x^3 goes 0 -> 1).
inline Jet ramp_integral(Jet t, double t0, double T) {
  const double x = (t.v - t0) / T;
  if (x <= 0) return Jet(0.0);
  if (x >= 1) return (t - Jet(t0 + T)) + Jet(0.5 * T);
  const Jet u = (t - Jet(t0)) * Jet(1.0 / T);
  return Jet(T) * (u * u * u - Jet(0.5) * u * u * u * u);
}

/// Integral of a raised-cosine rate burst of total angle `angle` over [ts, ts + T].
inline Jet spin_burst(Jet t, double ts, double T, double angle) {
  const double x = (t.v - ts) / T;
  if (x <= 0) return Jet(0.0);
  if (x >= 1) return Jet(angle);
  const Jet u = (t - Jet(ts)) * Jet(1.0 / T);
  return Jet(angle) * (u - Jet(1.0 / (2 * M_PI)) * sin(Jet(2 * M_PI) * u));
}

/// Body sway on top of the ellipse: each term swings as amplitude x (1 - cos(w t)) from rest,
/// so roll and pitch range over [0, 2 amplitude].
struct Sway {
  double heave = 0.05, heave_w = 3.0;  ///< m, rad/s
  double roll = 0.03, roll_w = 2.1;    ///< rad, rad/s
  double pitch = 0.02, pitch_w = 1.7;  ///< rad, rad/s
};

/// A racing-like run in a 120 x 90 m room: static for `t_static`, then round an ellipse
/// (40 x 25 m) accelerating to `peak_speed` m/s, with spin bursts (peak `spin_rate`, rad/s),
/// and a car's few degrees of roll/pitch and few centimetres of heave (`sway`).
inline Trajectory racing_trajectory(double t_static = 1.0, double peak_speed = 20.0,
                                    double spin_rate = 500.0 * M_PI / 180.0, Sway sway = {}) {
  const double a = 40.0, b = 25.0;
  const double w = peak_speed / a;  // rad/s of the ellipse parameter at full speed
  const double burst_T = 2 * (2 * M_PI) / spin_rate;  // a full turn with peak = spin_rate
  return Trajectory{[=](Jet t, Jet p[3], Jet e[3]) {
    const Jet th = Jet(w) * ramp_integral(t, t_static, 3.0) - Jet(M_PI / 2);
    p[0] = Jet(a) * cos(th);
    p[1] = Jet(b) * sin(th) + Jet(b);
    // Heave, roll and pitch start from rest: 1 - cos has zero value and rate at t_static
    // (a rate jump would be an impulse the IMU cannot see).
    const auto onset = [&](double amp, double w) {
      return t.v > t_static ? Jet(amp) * (Jet(1.0) - cos(Jet(w) * (t - Jet(t_static)))) : Jet(0.0);
    };
    p[2] = Jet(1.0) + onset(sway.heave, sway.heave_w);
    e[0] = onset(sway.roll, sway.roll_w);
    e[1] = onset(sway.pitch, sway.pitch_w);
    e[2] = th + Jet(M_PI / 2) + spin_burst(t, t_static + 5.0, burst_T, 2 * M_PI) -
           spin_burst(t, t_static + 8.0, burst_T, 2 * M_PI);
  }};
}

/// Room with poles around the track and a few boxes.
inline Scene racing_scene() {
  Scene s;
  s.room = Eigen::AlignedBox3d(Eigen::Vector3d(-60, -20, 0), Eigen::Vector3d(60, 70, 12));
  for (int i = 0; i < 24; ++i) {
    const double th = 2 * M_PI * i / 24.0;
    for (double off : {-7.0, 7.0}) {
      s.cylinders.push_back(
          {(40 + off) * std::cos(th), (25 + off) * std::sin(th) + 25, 0.25, 0.0, 3.0});
    }
  }
  s.boxes.emplace_back(Eigen::Vector3d(-10, 20, 0), Eigen::Vector3d(-6, 24, 2.5));
  s.boxes.emplace_back(Eigen::Vector3d(5, 28, 0), Eigen::Vector3d(9, 30, 4));
  s.boxes.emplace_back(Eigen::Vector3d(-17, 30, 0), Eigen::Vector3d(-14, 36, 1.5));
  s.boxes.emplace_back(Eigen::Vector3d(15, 12, 0), Eigen::Vector3d(20, 15, 3));
  return s;
}

}  // namespace limo::synthetic
