#include "limo/sim/sensors/spinning_lidar.hpp"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#if defined(__SSE__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#endif

#include "limo/sim/sensors/moving_bodies.hpp"
#include "limo/sim/sensors/random.hpp"

namespace limo::sim::sensors {

namespace {

constexpr int kPacket = 16;

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

// Embree recommends flush-to-zero / denormals-are-zero for speed (set per thread).
void set_ftz_daz() {
#if defined(__SSE__)
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
#endif
}

// A vector of L at head angle 0 turned about z by the head angle (cos ch, sin sh).
Eigen::Vector3d turn_by_head(const Eigen::Vector3d& a, double ch, double sh) {
  return {ch * a.x() - sh * a.y(), sh * a.x() + ch * a.y(), a.z()};
}

// One lane of a packet: an active ray from o along d up to max_range, or an idle one (valid 0,
// empty interval).
void set_packet_lane(RTCRayHit16& packet, int* valid, std::size_t i, const Eigen::Vector3f& o,
                     const Eigen::Vector3f& d, bool active, float max_range) {
  packet.ray.org_x[i] = o.x();
  packet.ray.org_y[i] = o.y();
  packet.ray.org_z[i] = o.z();
  packet.ray.dir_x[i] = d.x();
  packet.ray.dir_y[i] = d.y();
  packet.ray.dir_z[i] = d.z();
  packet.ray.tnear[i] = 0.f;
  packet.ray.tfar[i] = active ? max_range : -std::numeric_limits<float>::infinity();
  packet.ray.mask[i] = active ? 0xFFFFFFFFu : 0u;
  packet.ray.time[i] = 0.f;
  packet.ray.flags[i] = 0;
  packet.ray.id[i] = unsigned(i);
  packet.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
  packet.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  valid[i] = active ? -1 : 0;
}

// Stream offsets of the effects' own draws (the per-column noise streams are 0..2^62).
constexpr std::uint64_t kPhaseJitterStream = 0x4A49545445520000ull;  // "JITTER"

// The moving bodies in front of each active lane's static hit (or where it missed): such a lane
// then holds the moving hit, as geomID `first_moving` + the moving surface's index.
template <class TimeOf>
void hit_moving(const MovingBodies* moving, unsigned first_moving, RTCRayHit16& packet,
                std::size_t used, TimeOf&& time_of) {
  if (moving == nullptr || moving->bodies() == 0) return;
  for (std::size_t i = 0; i < used; ++i) {
    const Eigen::Vector3d o(packet.ray.org_x[i], packet.ray.org_y[i], packet.ray.org_z[i]);
    const Eigen::Vector3d d(packet.ray.dir_x[i], packet.ray.dir_y[i], packet.ray.dir_z[i]);
    const double norm = d.norm();
    const double t_far = packet.ray.tfar[i];  // the static hit's, or the ray's length on a miss
    const std::optional<MovingBodies::Hit> h =
        moving->intersect(o, d / norm, time_of(i), double(t_far) * norm);
    if (!h) continue;
    packet.ray.tfar[i] = float(h->range / norm);
    packet.hit.Ng_x[i] = float(h->normal.x());
    packet.hit.Ng_y[i] = float(h->normal.y());
    packet.hit.Ng_z[i] = float(h->normal.z());
    packet.hit.geomID[i] = first_moving + unsigned(h->surface);
  }
}

}  // namespace

void LidarEffects::validate() const {
  if (footprint_rays != 1 && footprint_rays != 7 && footprint_rays != 19 && footprint_rays != 37)
    throw std::invalid_argument("LidarEffects.footprint_rays must be 1, 7, 19 or 37 (got " +
                                std::to_string(footprint_rays) + ")");
  if (!(std::isfinite(spin_phase_jitter) && spin_phase_jitter >= 0 && spin_phase_jitter < 0.5))
    throw std::invalid_argument("LidarEffects.spin_phase_jitter must be in [0, 0.5) rad");
  if (!(std::isfinite(footprint_plane_tolerance) && footprint_plane_tolerance > 0))
    throw std::invalid_argument("LidarEffects.footprint_plane_tolerance must be > 0 m");
}

std::vector<Eigen::Vector2d> footprint_pattern(int n) {
  LidarEffects check;
  check.footprint_rays = n;
  check.validate();
  // Rings of 6k points around a centre point; each point sits at the radius that halves the area
  // of its ring's annulus, and every cell (centre disc, ring sector) has area pi / n.
  std::vector<Eigen::Vector2d> p{Eigen::Vector2d::Zero()};
  int cells = 1;
  double inner = std::sqrt(1.0 / n);
  for (int ring = 1; cells < n; ++ring) {
    const int k = 6 * ring;
    const double outer = std::sqrt(double(cells + k) / n);
    const double r = std::sqrt(0.5 * (inner * inner + outer * outer));
    for (int j = 0; j < k; ++j) {
      const double a = 2.0 * std::numbers::pi * j / k;
      p.emplace_back(r * std::cos(a), r * std::sin(a));
    }
    cells += k;
    inner = outer;
  }
  return p;
}

SpinningLidar::SpinningLidar(const EmbreeScene& scene, LidarModel model, SpinningLidarConfig config)
    : scene_(scene), model_(std::move(model)), config_(config) {
  model_.validate();
  if (config_.parallel_min_columns < 0)
    throw std::invalid_argument("SpinningLidarConfig.parallel_min_columns must be >= 0");
  if (!(config_.intensity_range_ref > 0))
    throw std::invalid_argument("SpinningLidarConfig.intensity_range_ref must be > 0");
  config_.effects.validate();
  if (config_.effects.footprint_range_noise && !(model_.echo_separation > 0))
    throw std::invalid_argument(
        "LidarEffects.footprint_range_noise needs the model's echo_separation (the pulse's range "
        "resolution) > 0");
  for (const Eigen::Vector2d& q : footprint_pattern(config_.effects.footprint_rays))
    pattern_.emplace_back(q.x() * 0.5 * model_.beam_divergence_horizontal,
                          q.y() * 0.5 * model_.beam_divergence_vertical);
  for (const Eigen::Vector2d& q : pattern_) {
    pattern_tan_.emplace_back(std::tan(q.x()), std::tan(q.y()));
    pattern_inv_norm_.push_back(1.0 / std::sqrt(1.0 + pattern_tan_.back().squaredNorm()));
  }
  // A beam's azimuth is spin * (head angle + rotation during its firing offset) + its azimuth
  // offset: its direction is the head rotation Rz(spin * head) applied to `direction0`.
  const double spin = model_.clockwise ? -1.0 : 1.0;
  for (std::size_t b = 0; b < model_.beams(); ++b) {
    const double delta =
        spin * 2.0 * std::numbers::pi * model_.rotation_rate * model_.beam_firing_offset(b) +
        model_.beam_azimuth_offset(b);
    const double el = model_.vertical_angle[b];
    const Eigen::Vector3d d0(std::cos(el) * std::cos(delta), std::cos(el) * std::sin(delta),
                             std::sin(el));
    Eigen::Vector3d h0 = Eigen::Vector3d::UnitZ().cross(d0);
    if (h0.norm() < 1e-9) h0 = Eigen::Vector3d::UnitY();
    h0.normalize();
    firing_order_.push_back(
        {std::uint16_t(b), model_.beam_firing_offset(b), d0, h0, d0.cross(h0).normalized()});
  }
  for (int c = 0; c < model_.columns; ++c) {
    const double head = spin * 2.0 * std::numbers::pi * double(c) / model_.columns;
    head_cos_sin_.emplace_back(std::cos(head), std::sin(head));
  }
  // Vertical neighbours: the beams next in elevation (the adaptive footprint's rule).
  std::vector<int> by_elevation(model_.beams());
  for (std::size_t b = 0; b < model_.beams(); ++b) by_elevation[b] = int(b);
  std::stable_sort(by_elevation.begin(), by_elevation.end(), [&](int a, int b) {
    return model_.vertical_angle[std::size_t(a)] < model_.vertical_angle[std::size_t(b)];
  });
  // The nearest beam at least half the vertical divergence away (else the farthest one), and
  // the nearest column at least half the horizontal divergence away: a footprint edge lies
  // between a pixel's central ray and theirs.
  ring_below_.assign(model_.beams(), -1);
  ring_above_.assign(model_.beams(), -1);
  const double half_v = 0.5 * model_.beam_divergence_vertical;
  for (std::size_t i = 0; i < by_elevation.size(); ++i) {
    const double el = model_.vertical_angle[std::size_t(by_elevation[i])];
    for (std::size_t j = i; j-- > 0;) {
      ring_below_[std::size_t(by_elevation[i])] = by_elevation[j];
      if (el - model_.vertical_angle[std::size_t(by_elevation[j])] >= half_v) break;
    }
    for (std::size_t j = i + 1; j < by_elevation.size(); ++j) {
      ring_above_[std::size_t(by_elevation[i])] = by_elevation[j];
      if (model_.vertical_angle[std::size_t(by_elevation[j])] - el >= half_v) break;
    }
  }
  neighbour_columns_ =
      std::max<std::int64_t>(1, std::int64_t(std::ceil(0.5 * model_.beam_divergence_horizontal /
                                                       (2.0 * std::numbers::pi / model_.columns))));
  std::stable_sort(firing_order_.begin(), firing_order_.end(),
                   [](const Beam& a, const Beam& b) { return a.firing_offset < b.firing_offset; });
}

std::int64_t SpinningLidar::column_index(double t) const {
  // A tiny tolerance so that a ray fired exactly at a column start maps to that column.
  return std::int64_t(
      std::floor((t - model_.phase) * model_.rotation_rate * model_.columns + 1e-6));
}

double SpinningLidar::column_time(std::int64_t g) const {
  return model_.phase + double(g) / (model_.rotation_rate * model_.columns);
}

std::int64_t SpinningLidar::sweep_index(double t) const {
  return floor_div(column_index(t), model_.columns);
}

double SpinningLidar::sweep_start_time(std::int64_t sweep) const {
  return column_time(sweep * std::int64_t(model_.columns));
}

std::vector<Eigen::Vector3d> SpinningLidar::footprint_directions(const Eigen::Vector3d& d) const {
  // Horizontal: about the spin axis (along the scan); vertical: across it, in the beam's plane.
  Eigen::Vector3d h = Eigen::Vector3d::UnitZ().cross(d);
  if (h.norm() < 1e-9) h = Eigen::Vector3d::UnitY();
  h.normalize();
  const Eigen::Vector3d v = d.cross(h).normalized();
  std::vector<Eigen::Vector3d> out;
  out.reserve(pattern_.size());
  for (std::size_t k = 0; k < pattern_.size(); ++k) out.push_back(footprint_direction(d, h, v, k));
  return out;
}

Eigen::Vector3d SpinningLidar::footprint_direction(const Eigen::Vector3d& d,
                                                   const Eigen::Vector3d& h,
                                                   const Eigen::Vector3d& v, std::size_t k) const {
  if (k == 0) return d.normalized();  // the pattern's centre: (0, 0)
  const Eigen::Vector2d& q = pattern_tan_[k];
  return (d + q.x() * h - q.y() * v).normalized();
}

Eigen::Vector2d SpinningLidar::head_cos_sin(std::int64_t g) const {
  const std::int64_t sweep = floor_div(g, model_.columns);
  const std::int64_t column = g - sweep * model_.columns;
  double ch = head_cos_sin_[std::size_t(column)].x(), sh = head_cos_sin_[std::size_t(column)].y();
  if (config_.effects.spin_phase_jitter > 0) {
    const double e = (model_.clockwise ? -1.0 : 1.0) * phase_error(g);
    const double c = std::cos(e), s = std::sin(e);
    const double ch2 = ch * c - sh * s, sh2 = sh * c + ch * s;
    ch = ch2;
    sh = sh2;
  }
  return {ch, sh};
}

double SpinningLidar::phase_error(std::int64_t g) const {
  const double sigma = config_.effects.spin_phase_jitter;
  if (!(sigma > 0)) return 0.0;
  // One draw per revolution start (its own stream per revolution: independent of call cuts),
  // linear in between: continuous, bounded, as a phase-locked motor's error.
  const std::int64_t k = floor_div(g, model_.columns);
  const double u = double(g - k * model_.columns) / model_.columns;
  auto knot = [&](std::int64_t sweep) {
    Rng rng(config_.seed, kPhaseJitterStream + std::uint64_t(sweep));
    return sigma * rng.normal();
  };
  return (1.0 - u) * knot(k) + u * knot(k + 1);
}

void SpinningLidar::scan(const Eigen::Isometry3d& T_world_lidar_a, double t_a,
                         const Eigen::Isometry3d& T_world_lidar_b, double t_b,
                         std::vector<limo::Point>& out, std::vector<PointTag>* tags) const {
  if (!std::isfinite(t_a) || !std::isfinite(t_b))
    throw std::invalid_argument("SpinningLidar::scan: non-finite time");
  if (t_b < t_a)
    throw std::invalid_argument("SpinningLidar::scan: time goes backwards (t_b = " +
                                std::to_string(t_b) + " < t_a = " + std::to_string(t_a) + ")");
  if (t_b == t_a) return;
  set_ftz_daz();
  const Motion motion(t_a, t_b, T_world_lidar_a, T_world_lidar_b);
  // Columns that may hold a ray fired in (t_a, t_b]: from the one containing t_a to the one
  // containing t_b (firing offsets are in [0, column_period)).
  const std::int64_t g_first = column_index(t_a) - 1, g_last = column_index(t_b);
  const std::int64_t n = g_last - g_first + 1;
  const bool parallel = config_.parallel_min_columns > 0 && n >= config_.parallel_min_columns;
  // Adaptive footprint: the central rays of these columns and one on either side first.
  const LidarEffects& fx = config_.effects;
  const bool adaptive = fx.active() && fx.footprint_rays > 1 && fx.footprint_adaptive;
  thread_local CentreTable table;
  if (adaptive) {
    table.g0 = g_first - neighbour_columns_;
    table.g1 = g_last + neighbour_columns_;
    table.beams = model_.beams();
    table.hits.assign(std::size_t(table.g1 - table.g0 + 1) * table.beams, CentreHit{});
    table.poses.resize(table.hits.size());
    if (parallel) {
      CentreTable& shared = table;
      tbb::parallel_for(table.g0, table.g1 + 1, [&](std::int64_t g) {
        set_ftz_daz();
        cast_centres(g, motion, shared);
      });
    } else {
      for (std::int64_t g = table.g0; g <= table.g1; ++g) cast_centres(g, motion, table);
    }
  }
  const CentreTable* centres = adaptive ? &table : nullptr;
  if (!parallel) {
    for (std::int64_t g = g_first; g <= g_last; ++g) cast_column(g, motion, out, tags, centres);
    return;
  }
  // Long intervals: columns in parallel into their own buffers, joined in order (deterministic).
  std::vector<std::vector<limo::Point>> points(static_cast<std::size_t>(n));
  std::vector<std::vector<PointTag>> column_tags(tags ? std::size_t(n) : 0);
  tbb::parallel_for(std::int64_t(0), n, [&](std::int64_t i) {
    set_ftz_daz();
    cast_column(g_first + i, motion, points[i], tags ? &column_tags[i] : nullptr, centres);
  });
  for (std::int64_t i = 0; i < n; ++i) {
    out.insert(out.end(), points[i].begin(), points[i].end());
    if (tags) tags->insert(tags->end(), column_tags[i].begin(), column_tags[i].end());
  }
}

void SpinningLidar::cast_column(std::int64_t g, const Motion& motion, std::vector<limo::Point>& out,
                                std::vector<PointTag>* tags, const CentreTable* centres) const {
  if (config_.effects.active()) {
    cast_column_effects(g, motion, out, tags, centres);
    return;
  }
  const double t_a = motion.t_a, t_b = motion.t_b;
  const std::size_t B = model_.beams();
  const double t_column = column_time(g);
  const std::int64_t sweep = floor_div(g, model_.columns);
  const std::int64_t column = g - sweep * model_.columns;
  const double t_sweep = sweep_start_time(sweep);
  const double ch = head_cos_sin_[std::size_t(column)].x(),
               sh = head_cos_sin_[std::size_t(column)].y();

  // Noise and dropout draws for every beam of the column, in ring order, from the column's own
  // stream: identical however the (t_a, t_b] intervals cut the column.
  // (Draws are skipped when noise and dropout are off: nothing depends on them then.)
  const bool draw = model_.range_noise_sigma > 0 || model_.dropout_probability > 0 ||
                    model_.dropout_range_start > 0;
  thread_local std::vector<double> noise, coin;
  noise.assign(B, 0.0);
  coin.assign(B, 1.0);
  if (draw) {
    Rng rng(config_.seed, std::uint64_t(g));
    for (std::size_t b = 0; b < B; ++b) {
      noise[b] = rng.normal();
      coin[b] = rng.uniform();
    }
  }

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[kPacket];
  const Beam* lane_beam[kPacket];
  double lane_t[kPacket];
  // Beam direction in L at this column's head angle.
  auto direction_in_lidar = [ch, sh](const Beam& beam) {
    return turn_by_head(beam.direction0, ch, sh);
  };
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  double T_time = std::numeric_limits<double>::quiet_NaN();
  auto* rtc_scene = static_cast<RTCScene>(scene_.rtc_scene());
  const unsigned first_moving = unsigned(scene_.surfaces().size());
  std::uint64_t rays = 0;

  auto set_lane = [&](int i, const Eigen::Vector3f& o, const Eigen::Vector3f& d, bool active) {
    set_packet_lane(packet, valid, i, o, d, active, float(model_.max_range));
  };

  std::size_t next = 0;
  while (next < B) {
    // Fill one packet with the next rays of this column that fire inside (t_a, t_b].
    int used = 0;
    for (; next < B && used < kPacket; ++next) {
      const Beam& beam = firing_order_[next];
      const double t = t_column + beam.firing_offset;
      if (!(t > t_a && t <= t_b)) continue;
      if (t != T_time) {  // beams fired together share one interpolated pose
        T = motion.at(t);
        T_time = t;
      }
      const Eigen::Vector3d d_w = T.linear() * direction_in_lidar(beam);
      const Eigen::Vector3d o_w = T.translation();
      lane_beam[used] = &beam;
      lane_t[used] = t;
      set_lane(used, o_w.cast<float>(), d_w.cast<float>(), true);
      ++used;
    }
    if (used == 0) break;
    // Idle lanes carry a finite, empty ray too: Embree's 16-wide call is split into
    // 8-wide packets on AVX2-only machines, and its (in Debian's build, enabled)
    // assertions check every lane's ray.
    for (int i = used; i < kPacket; ++i)
      set_lane(i, Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitX(), false);
    rtcIntersect16(valid, rtc_scene, &context, &packet);
    hit_moving(moving_, first_moving, packet, std::size_t(used),
               [&](std::size_t i) { return lane_t[i]; });
    rays += unsigned(used);

    for (int i = 0; i < used; ++i) {
      if (packet.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
      const double range = packet.ray.tfar[i];
      if (range < model_.min_range || range > model_.max_range) continue;
      const Beam& beam = *lane_beam[i];
      // Random dropout plus a range-dependent dropout growing to 1 at max_range.
      double p_drop = model_.dropout_probability;
      if (model_.dropout_range_start > 0 && range > model_.dropout_range_start)
        p_drop = 1.0 - (1.0 - p_drop) * (1.0 - (range - model_.dropout_range_start) /
                                                   (model_.max_range - model_.dropout_range_start));
      if (p_drop > 0 && coin[beam.ring] < p_drop) continue;
      const double measured = range + model_.range_noise_sigma * noise[beam.ring];
      if (measured <= 0) continue;
      // Intensity: Lambertian reflectivity * cos(incidence), falling as 1/r^2 past the reference
      // range.
      const Eigen::Vector3d n(packet.hit.Ng_x[i], packet.hit.Ng_y[i], packet.hit.Ng_z[i]);
      const Eigen::Vector3d d_w(packet.ray.dir_x[i], packet.ray.dir_y[i], packet.ray.dir_z[i]);
      const double cos_incidence = std::abs(n.dot(d_w)) / std::max(n.norm() * d_w.norm(), 1e-12);
      const double r_ratio = config_.intensity_range_ref / range;
      const double falloff = std::min(1.0, r_ratio * r_ratio);
      const SurfaceInfo& surface = surface_info(packet.hit.geomID[i]);
      const double intensity =
          std::clamp(255.0 * surface.reflectivity_at(packet.ray.org_z[i] + range * d_w.z()) *
                         cos_incidence * falloff,
                     0.0, 255.0);

      limo::Point p;
      // Scalar on purpose: an Eigen temporary here costs a store-forwarding stall (perf).
      const Eigen::Vector3d& d0 = beam.direction0;
      p.x = float(measured * (ch * d0.x() - sh * d0.y()));
      p.y = float(measured * (sh * d0.x() + ch * d0.y()));
      p.z = float(measured * d0.z());
      p.intensity = float(intensity);
      p.t = lane_t[i];
      p.ring = beam.ring;
      const bool moving = packet.hit.geomID[i] >= first_moving;
      if (moving) p.label = limo::kLabelMoving;
      out.push_back(p);
      if (tags)
        tags->push_back({sweep, std::uint32_t(column), float(lane_t[i] - t_sweep),
                         packet.hit.geomID[i], false, moving});
    }
  }
  rays_cast_.fetch_add(rays, std::memory_order_relaxed);
}

}  // namespace limo::sim::sensors

namespace limo::sim::sensors {

// Central ray of every beam of column g (all beams, fired in this call or not: the poses of the
// others are clamped to the call's interval, exact for a still sensor and within the motion over
// one firing sequence otherwise), for the adaptive footprint's neighbour test.
void SpinningLidar::cast_centres(std::int64_t g, const Motion& motion, CentreTable& table) const {
  const std::size_t B = model_.beams();
  const double t_column = column_time(g);
  const Eigen::Vector2d cs = head_cos_sin(g);
  const double ch = cs.x(), sh = cs.y();
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[kPacket];
  int lane_ring[kPacket];
  auto* rtc_scene = static_cast<RTCScene>(scene_.rtc_scene());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  double T_time = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t first = 0; first < B; first += kPacket) {
    const std::size_t used = std::min<std::size_t>(kPacket, B - first);
    for (std::size_t i = 0; i < std::size_t(kPacket); ++i) {
      const bool active = i < used;
      Eigen::Vector3f o = Eigen::Vector3f::Zero(), d = Eigen::Vector3f::UnitX();
      if (active) {
        const Beam& beam = firing_order_[first + i];
        const double t = t_column + beam.firing_offset;
        if (t != T_time) {
          T = motion.at(t);
          T_time = t;
        }
        table.poses[std::size_t(g - table.g0) * B + first + i] = T;
        const Eigen::Vector3d d_l = turn_by_head(beam.direction0, ch, sh);
        o = T.translation().cast<float>();
        d = (T.linear() * d_l).normalized().cast<float>();  // footprint_direction(.., 0)
        lane_ring[i] = beam.ring;
      }
      set_packet_lane(packet, valid, i, o, d, active, float(model_.max_range));
    }
    rtcIntersect16(valid, rtc_scene, &context, &packet);
    hit_moving(moving_, unsigned(scene_.surfaces().size()), packet, used,
               [&](std::size_t i) { return t_column + firing_order_[first + i].firing_offset; });
    for (std::size_t i = 0; i < used; ++i) {
      CentreHit& c = table.hits[std::size_t(g - table.g0) * B + std::size_t(lane_ring[i])];
      if (packet.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
      const Eigen::Vector3f n(packet.hit.Ng_x[i], packet.hit.Ng_y[i], packet.hit.Ng_z[i]);
      const Eigen::Vector3f o(packet.ray.org_x[i], packet.ray.org_y[i], packet.ray.org_z[i]);
      const Eigen::Vector3f d(packet.ray.dir_x[i], packet.ray.dir_y[i], packet.ray.dir_z[i]);
      c.range = packet.ray.tfar[i];
      c.point = o + c.range * d;
      c.normal = n.norm() > 0 ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f::Zero();
      c.geom = packet.hit.geomID[i];
    }
  }
  rays_cast_.fetch_add(B, std::memory_order_relaxed);
}

// A footprint can straddle a depth edge only if a neighbouring pixel's central ray tells of one:
// it misses where this one hits (or hits where this one misses), meets another surface, or lies
// off this hit's tangent plane. Edges between the neighbours' rays that touch none of them
// (objects thinner than the pixel spacing) are not seen: the full footprint can differ there.
bool SpinningLidar::needs_footprint(const CentreTable& table, std::int64_t g, int ring) const {
  const CentreHit* c = table.at(g, ring);
  const CentreHit* nb[4] = {
      table.at(g - neighbour_columns_, ring), table.at(g + neighbour_columns_, ring),
      table.at(g, ring_below_[std::size_t(ring)]), table.at(g, ring_above_[std::size_t(ring)])};
  const float tol = float(config_.effects.footprint_plane_tolerance);
  for (const CentreHit* q : nb) {
    if (!q) continue;
    if ((q->range < 0) != (c->range < 0)) return true;
    if (c->range < 0) continue;
    if (q->geom != c->geom) return true;
    if (std::abs(c->normal.dot(q->point - c->point)) > tol) return true;
  }
  return false;
}

// One column with LidarEffects: every beam casts its footprint rays; their hits are grouped into
// echoes (ranges closer than echo_separation merge, as one received pulse), each echo's range is
// the power-weighted mean of its rays' ranges (a mixed pixel when it spans two surfaces), and the
// strongest echo is the return (Velodyne's default "strongest" mode, the OS1's single return).
// With `centres` (adaptive footprint) a pixel that needs_footprint() not has its footprint rays
// intersected with its central hit's plane instead of cast.
void SpinningLidar::cast_column_effects(std::int64_t g, const Motion& motion,
                                        std::vector<limo::Point>& out, std::vector<PointTag>* tags,
                                        const CentreTable* centres) const {
  const LidarEffects& fx = config_.effects;
  const std::size_t B = model_.beams(), K = pattern_.size();
  const double t_column = column_time(g);
  const std::int64_t sweep = floor_div(g, model_.columns);
  const std::int64_t column = g - sweep * model_.columns;
  const double t_sweep = sweep_start_time(sweep);
  const Eigen::Vector2d cs = head_cos_sin(g);
  const double ch = cs.x(), sh = cs.y();

  // The same per-column draws, in ring order, as the single-ray path.
  const bool draw = model_.range_noise_sigma > 0 || model_.dropout_probability > 0 ||
                    model_.dropout_range_start > 0 || fx.footprint_range_noise;
  thread_local std::vector<double> noise, coin;
  noise.assign(B, 0.0);
  coin.assign(B, 1.0);
  if (draw) {
    Rng rng(config_.seed, std::uint64_t(g));
    for (std::size_t b = 0; b < B; ++b) {
      noise[b] = rng.normal();
      coin[b] = rng.uniform();
    }
  }

  // The beams of this column fired in (t_a, t_b], and all their footprint rays (world frame);
  // `cast` lists the rays to intersect with the scene, the others are set from their plane.
  struct Fired {
    const Beam* beam;
    double t;
    bool cast;
    Eigen::Vector3d d, h, v;  // the beam's axes in the world frame (footprint_direction)
  };
  thread_local std::vector<Fired> fired;
  thread_local std::vector<Eigen::Vector3f> origin, direction;
  thread_local std::vector<std::size_t> cast;  // ray index f K + k of each direction
  thread_local std::vector<float> hit_range, hit_cos, hit_z;
  thread_local std::vector<unsigned> hit_geom;
  fired.clear();
  origin.clear();
  direction.clear();
  cast.clear();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  double T_time = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t j = 0; j < B; ++j) {
    const Beam& beam = firing_order_[j];
    const double t = t_column + beam.firing_offset;
    if (!(t > motion.t_a && t <= motion.t_b)) continue;
    if (centres) {  // the pose the central ray was cast from, motion.at(t)
      T = centres->poses[std::size_t(g - centres->g0) * B + j];
    } else if (t != T_time) {
      T = motion.at(t);
      T_time = t;
    }
    // The beam's axes turned by the head angle (z x d turns with d about z).
    const Eigen::Vector3d d_l = turn_by_head(beam.direction0, ch, sh),
                          h = turn_by_head(beam.across0, ch, sh),
                          v = turn_by_head(beam.up0, ch, sh);
    const bool full = !centres || needs_footprint(*centres, g, beam.ring);
    // footprint_direction in the world frame: the beam's axes rotated once.
    const std::size_t f = fired.size();
    fired.push_back({&beam, t, full, T.linear() * d_l, T.linear() * h, T.linear() * v});
    origin.push_back(T.translation().cast<float>());
    if (!full) continue;
    for (std::size_t k = 0; k < K; ++k) {
      cast.push_back(f * K + k);
      direction.push_back(footprint_direction(fired[f].d, fired[f].h, fired[f].v, k).cast<float>());
    }
  }
  const std::size_t n_rays = fired.size() * K;
  hit_range.assign(n_rays, -1.f);
  hit_cos.assign(n_rays, 0.f);
  hit_z.assign(n_rays, 0.f);
  hit_geom.assign(n_rays, RTC_INVALID_GEOMETRY_ID);

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[kPacket];
  auto* rtc_scene = static_cast<RTCScene>(scene_.rtc_scene());
  for (std::size_t first = 0; first < cast.size(); first += kPacket) {
    const std::size_t used = std::min<std::size_t>(kPacket, cast.size() - first);
    for (std::size_t i = 0; i < std::size_t(kPacket); ++i) {
      const bool active = i < used;
      const Eigen::Vector3f o = active ? origin[cast[first + i] / K] : Eigen::Vector3f::Zero();
      const Eigen::Vector3f d = active ? direction[first + i] : Eigen::Vector3f::UnitX();
      set_packet_lane(packet, valid, i, o, d, active, float(model_.max_range));
    }
    rtcIntersect16(valid, rtc_scene, &context, &packet);
    hit_moving(moving_, unsigned(scene_.surfaces().size()), packet, used,
               [&](std::size_t i) { return fired[cast[first + i] / K].t; });
    for (std::size_t i = 0; i < used; ++i) {
      if (packet.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
      const std::size_t r = cast[first + i];
      const Eigen::Vector3d n(packet.hit.Ng_x[i], packet.hit.Ng_y[i], packet.hit.Ng_z[i]);
      const Eigen::Vector3d d = direction[first + i].cast<double>();
      hit_range[r] = packet.ray.tfar[i];
      hit_cos[r] = float(std::abs(n.dot(d)) / std::max(n.norm() * d.norm(), 1e-12));
      hit_z[r] = packet.ray.org_z[i] + packet.ray.tfar[i] * float(d.z());
      hit_geom[r] = packet.hit.geomID[i];
    }
  }
  rays_cast_.fetch_add(cast.size(), std::memory_order_relaxed);
  // The others: their rays meet the plane of the central hit. In the beam's axes a footprint
  // ray is (d + tx h - ty v) / sqrt(1 + tx^2 + ty^2) (footprint_direction), so its cosine with
  // the plane's normal and its height follow from three dot products per pixel.
  for (std::size_t f = 0; f < fired.size(); ++f) {
    if (fired[f].cast) continue;
    const CentreHit& c = *centres->at(g, fired[f].beam->ring);
    if (c.range < 0) continue;  // the pixel and its neighbours all miss
    const Eigen::Vector3d n = c.normal.cast<double>();
    const Eigen::Vector3d o = origin[f].cast<double>();
    const double dist = n.dot(c.point.cast<double>() - o);
    const Eigen::Vector3d& d = fired[f].d;
    const Eigen::Vector3d& h = fired[f].h;
    const Eigen::Vector3d& v = fired[f].v;
    const double nd = n.dot(d), nh = n.dot(h), nv = n.dot(v);
    for (std::size_t k = 0; k < K; ++k) {
      const std::size_t r = f * K + k;
      const double tx = pattern_tan_[k].x(), ty = pattern_tan_[k].y(), s = pattern_inv_norm_[k];
      const double dn = (nd + tx * nh - ty * nv) * s;
      if (!(std::abs(dn) > 1e-9)) continue;
      const double range = dist / dn;
      if (!(range >= 0.0 && range <= model_.max_range)) continue;
      hit_range[r] = float(range);
      hit_cos[r] = float(std::abs(dn));
      hit_z[r] = float(o.z() + range * (d.z() + tx * h.z() - ty * v.z()) * s);
      hit_geom[r] = c.geom;
    }
  }

  const double share = 1.0 / double(K);
  const double p_min =
      (fx.detection_threshold && model_.detection_range > 0)
          ? model_.detection_reflectivity / (model_.detection_range * model_.detection_range)
          : 0.0;
  struct Part {
    double range, power, reflect_cos;
    unsigned geom;
  };
  thread_local std::vector<Part> parts;
  for (std::size_t f = 0; f < fired.size(); ++f) {
    const Beam& beam = *fired[f].beam;
    parts.clear();
    double range_lo = std::numeric_limits<double>::infinity(), range_hi = -range_lo;
    for (std::size_t k = 0; k < K; ++k) {
      const std::size_t r = f * K + k;
      if (hit_range[r] < 0) continue;
      const double range = hit_range[r];
      const double rc =
          double(surface_info(hit_geom[r]).reflectivity_at(hit_z[r])) * double(hit_cos[r]);
      parts.push_back({range, share * rc / std::max(range * range, 1e-6), rc, hit_geom[r]});
      range_lo = std::min(range_lo, range);
      range_hi = std::max(range_hi, range);
    }
    if (parts.empty()) continue;
    // Echoes: runs of parts whose consecutive ranges are closer than the echo separation. When
    // the whole spread is within it (most pixels) they are one echo, and no order is needed.
    const bool one_echo = range_hi - range_lo <= model_.echo_separation;
    if (!one_echo) {
      std::sort(parts.begin(), parts.end(),
                [](const Part& a, const Part& b) { return a.range < b.range; });
    }
    double best_power = -1.0, best_range = 0.0, best_var = 0.0, best_reflect_cos = 0.0;
    unsigned best_geom = 0;
    bool best_mixed = false;
    for (std::size_t a = 0; a < parts.size();) {
      std::size_t e = one_echo ? parts.size() : a + 1;
      while (e < parts.size() && parts[e].range - parts[e - 1].range <= model_.echo_separation) ++e;
      double power = 0.0, reflect_cos = 0.0, strongest = -1.0;
      unsigned geom = parts[a].geom;
      bool mixed = false;
      for (std::size_t i = a; i < e; ++i) {
        power += parts[i].power;
        reflect_cos += share * parts[i].reflect_cos;
        mixed = mixed || parts[i].geom != parts[a].geom;
        if (parts[i].power > strongest) {
          strongest = parts[i].power;
          geom = parts[i].geom;
        }
      }
      // Power-weighted range and spread (plain mean when no power: all rays grazing).
      double wsum = 0.0, mean = 0.0, var = 0.0;
      for (std::size_t i = a; i < e; ++i) {
        const double w = power > 0 ? parts[i].power : 1.0;
        wsum += w;
        mean += w * parts[i].range;
      }
      mean /= wsum;
      for (std::size_t i = a; i < e; ++i) {
        const double w = power > 0 ? parts[i].power : 1.0;
        var += w * (parts[i].range - mean) * (parts[i].range - mean);
      }
      var /= wsum;
      if (power > best_power) {
        best_power = power;
        best_range = mean;
        best_var = var;
        best_reflect_cos = reflect_cos;
        best_geom = geom;
        best_mixed = mixed;
      }
      a = e;
    }
    const double range = best_range;
    if (range < model_.min_range || range > model_.max_range) continue;
    if (best_power < p_min) continue;  // too weak to be detected
    double p_drop = model_.dropout_probability;
    if (model_.dropout_range_start > 0 && range > model_.dropout_range_start)
      p_drop = 1.0 - (1.0 - p_drop) * (1.0 - (range - model_.dropout_range_start) /
                                                 (model_.max_range - model_.dropout_range_start));
    if (p_drop > 0 && coin[beam.ring] < p_drop) continue;
    // Pulse stretching (LidarEffects::footprint_range_noise): the echo's width over the pulse's.
    const double pulse_sigma = model_.echo_separation / 2.3548;  // FWHM = 2 sqrt(2 ln 2) sigma
    const double sigma =
        fx.footprint_range_noise
            ? model_.range_noise_sigma * std::sqrt(1.0 + best_var / (pulse_sigma * pulse_sigma))
            : model_.range_noise_sigma;
    const double measured = range + sigma * noise[beam.ring];
    if (measured <= 0) continue;
    const double r_ratio = config_.intensity_range_ref / range;
    const double intensity =
        std::clamp(255.0 * best_reflect_cos * std::min(1.0, r_ratio * r_ratio), 0.0, 255.0);
    limo::Point p;
    const Eigen::Vector3d& d0 = beam.direction0;
    p.x = float(measured * (ch * d0.x() - sh * d0.y()));
    p.y = float(measured * (sh * d0.x() + ch * d0.y()));
    p.z = float(measured * d0.z());
    p.intensity = float(intensity);
    p.t = fired[f].t;
    p.ring = beam.ring;
    const bool moving = best_geom >= unsigned(scene_.surfaces().size());
    if (moving) p.label = limo::kLabelMoving;
    out.push_back(p);
    if (tags)
      tags->push_back({sweep, std::uint32_t(column), float(fired[f].t - t_sweep), best_geom,
                       best_mixed, moving});
  }
}

const SurfaceInfo& SpinningLidar::surface_info(unsigned id) const {
  const auto& fixed = scene_.surfaces();
  return id < fixed.size() ? fixed[id] : moving_->surfaces()[id - fixed.size()];
}

}  // namespace limo::sim::sensors
