#include "limo/sim/world/track_layouts.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace limo::sim::world {

namespace {

constexpr double kPi = std::numbers::pi;

/// Points every ~spacing on a circle arc from angle a0 by sweep (signed) around c.
void append_arc(std::vector<Eigen::Vector2d>& out, const Eigen::Vector2d& c, double r, double a0,
                double sweep, double spacing) {
  const int n = std::max(1, int(std::ceil(std::abs(sweep) * r / spacing)));
  for (int i = 1; i <= n; ++i) {
    const double a = a0 + sweep * double(i) / double(n);
    out.push_back(c + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
}

void append_line(std::vector<Eigen::Vector2d>& out, const Eigen::Vector2d& to, double spacing) {
  const Eigen::Vector2d from = out.back();
  const int n = std::max(1, int(std::ceil((to - from).norm() / spacing)));
  for (int i = 1; i <= n; ++i) out.push_back(from + (to - from) * double(i) / double(n));
}

void cones_on_circle(Track& t, const Eigen::Vector2d& c, double r, double spacing, ConeType type,
                     const Eigen::Vector2d& avoid_centre, double avoid_radius) {
  const int n = std::max(8, int(std::round(2 * kPi * r / spacing)));
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * double(i) / double(n);
    const Eigen::Vector2d p = c + r * Eigen::Vector2d(std::cos(a), std::sin(a));
    if ((p - avoid_centre).norm() < avoid_radius) continue;  // keep the other circle's lane free
    t.cones.push_back({p, type});
  }
}

}  // namespace

Track make_skidpad(const SkidpadParams& p) {
  const double half = p.centre_distance / 2;
  const double r_in = p.inner_diameter / 2;
  const double r_out = r_in + p.track_width;
  const double r_mid = r_in + p.track_width / 2;
  const Eigen::Vector2d c_right(0, -half), c_left(0, half);
  Track t;
  t.name = "skidpad";
  t.closed = false;
  // Cones: inner circles (yellow right, blue left), outer circles, gaps where lanes cross.
  cones_on_circle(t, c_right, r_in, p.cone_spacing, ConeType::kYellow, c_left, 0);
  cones_on_circle(t, c_left, r_in, p.cone_spacing, ConeType::kBlue, c_right, 0);
  cones_on_circle(t, c_right, r_out, p.cone_spacing * 1.5, ConeType::kBlue, c_left, r_out);
  cones_on_circle(t, c_left, r_out, p.cone_spacing * 1.5, ConeType::kYellow, c_right, r_out);
  // Timing line: big orange cones at the crossing, orange lane cones in and out.
  t.cones.push_back({{0, r_out - half + 0.3}, ConeType::kBigOrange});
  t.cones.push_back({{0, -(r_out - half + 0.3)}, ConeType::kBigOrange});
  for (double x = -p.lead_in; x <= -r_out * 0.8; x += p.cone_spacing * 2) {
    t.cones.push_back({{x, p.track_width / 2}, ConeType::kOrange});
    t.cones.push_back({{x, -p.track_width / 2}, ConeType::kOrange});
    t.cones.push_back({{-x, p.track_width / 2}, ConeType::kOrange});
    t.cones.push_back({{-x, -p.track_width / 2}, ConeType::kOrange});
  }
  t.start = {{-p.lead_in, 0.0}, 0.0};
  // Centreline: lead-in, 2 clockwise laps right, 2 counter-clockwise laps left, exit.
  std::vector<Eigen::Vector2d> c{{-p.lead_in - 5.0, 0.0}};  // from behind the car's rear axle
  const double step = 0.5;
  append_line(c, {0.0, 0.0}, step);
  const double a_right = std::atan2(0.0 - c_right.y(), 0.0);  // +pi/2: the crossing point
  append_arc(c, c_right, r_mid, a_right, -4 * kPi, step);
  const double a_left = std::atan2(0.0 - c_left.y(), 0.0);  // -pi/2
  append_arc(c, c_left, r_mid, a_left, 4 * kPi, step);
  append_line(c, {p.lead_in, 0.0}, step);
  t.build_from_centreline(Polyline(std::move(c), false), p.track_width / 2);
  return t;
}

Track make_acceleration(const AccelerationParams& p) {
  Track t;
  t.name = "acceleration";
  t.closed = false;
  const double total = p.length + p.braking_length;
  const double hw = p.track_width / 2;
  for (double x = 0.0; x <= total + 1e-9; x += p.cone_spacing) {
    const bool braking = x > p.length + 1e-9;
    t.cones.push_back({{x, hw}, braking ? ConeType::kOrange : ConeType::kBlue});
    t.cones.push_back({{x, -hw}, braking ? ConeType::kOrange : ConeType::kYellow});
  }
  for (double x : {0.0, p.length}) {  // start and finish gates
    t.cones.push_back({{x, hw + 0.6}, ConeType::kBigOrange});
    t.cones.push_back({{x, -hw - 0.6}, ConeType::kBigOrange});
  }
  t.start = {{-p.start_offset, 0.0}, 0.0};
  // The centreline (the driver's path; it brakes to a stop at its end) ends with the braking
  // zone: 20 m past it the car met the venue's barrier (surroundings, 12 m beyond the cones) at
  // 10 m/s in every acceleration run.
  std::vector<Eigen::Vector2d> c;
  for (double x = -20.0; x <= total + 1e-9; x += 0.5) c.emplace_back(x, 0.0);
  t.build_from_centreline(Polyline(std::move(c), false), hw);
  return t;
}

Track make_track_from_centreline(const Polyline& centreline, double track_width, double spacing,
                                 const std::string& name) {
  Track t;
  t.name = name;
  t.closed = centreline.closed();
  t.start = {centreline.points().front(), 0.0};
  const Eigen::Vector2d d = centreline.tangent_at(0.0);
  t.start.yaw = std::atan2(d.y(), d.x());
  t.build_from_centreline(centreline, track_width / 2);
  for (const Polyline* side : {&t.left_boundary(), &t.right_boundary()}) {
    const bool left = side == &t.left_boundary();
    const int n = std::max(2, int(std::ceil(side->length() / spacing)));
    const int count = t.closed ? n : n + 1;
    for (int i = 0; i < count; ++i) {
      t.cones.push_back({side->point_at(side->length() * double(i) / double(n)),
                         left ? ConeType::kBlue : ConeType::kYellow});
    }
  }
  // Start gate: big orange cones just outside the boundaries at s = 0.
  const Eigen::Vector2d nrm(-d.y(), d.x());
  t.cones.push_back({t.start.xy + (track_width / 2 + 0.5) * nrm, ConeType::kBigOrange});
  t.cones.push_back({t.start.xy - (track_width / 2 + 0.5) * nrm, ConeType::kBigOrange});
  return t;
}

Track make_trackdrive(const TrackdriveParams& p) {
  if (p.harmonics < 1) throw std::invalid_argument("TrackdriveParams.harmonics must be >= 1");
  std::mt19937_64 rng(p.seed);
  std::uniform_real_distribution<double> phase(0.0, 2 * kPi), amp(0.3, 1.0);
  std::vector<double> a(p.harmonics), ph(p.harmonics);
  double sum = 0;
  for (int k = 0; k < p.harmonics; ++k) {
    a[k] = amp(rng) / double(k + 1);
    ph[k] = phase(rng);
    sum += a[k];
  }
  for (auto& v : a) v *= p.radius_variation / sum;
  const int n = 720;
  for (double scale = 1.0; scale > 0.0; scale -= 0.05) {
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < n; ++i) {
      const double th = 2 * kPi * double(i) / n;
      double r = 1.0;
      for (int k = 0; k < p.harmonics; ++k) r += scale * a[k] * std::cos((k + 2) * th + ph[k]);
      pts.push_back(p.mean_radius * r * Eigen::Vector2d(std::cos(th), std::sin(th)));
    }
    Polyline line(pts, true);
    // Tightest turn radius must stay above min_radius.
    double kmax = 0;
    for (int i = 0; i < n; ++i) {
      const auto &pa = pts[(i + n - 1) % n], &pb = pts[i], &pc = pts[(i + 1) % n];
      const double den = (pb - pa).norm() * (pc - pb).norm() * (pc - pa).norm();
      const Eigen::Vector2d u = pb - pa, w = pc - pb;
      kmax = std::max(kmax, std::abs(2 * (u.x() * w.y() - u.y() * w.x()) / den));
    }
    if (1.0 / kmax >= p.min_radius || scale <= 0.05) {
      auto t = make_track_from_centreline(line.resampled(0.5), p.track_width, p.cone_spacing,
                                          "trackdrive_" + std::to_string(p.seed));
      return t;
    }
  }
  throw std::logic_error("make_trackdrive: unreachable");
}

}  // namespace limo::sim::world
