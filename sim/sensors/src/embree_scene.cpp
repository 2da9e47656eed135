#include "limo/sim/sensors/embree_scene.hpp"

#include <embree3/rtcore.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "common/geometry.hpp"

namespace limo::sim::sensors {

namespace {

enum class Shape { kTriangles, kSphere, kCylinder, kCapsule, kHeightField };

SurfaceKind kind_from_name(const std::string& name, int type) {
  if (name.starts_with("cone_big_orange")) return SurfaceKind::kConeBigOrange;
  if (name.starts_with("cone_orange")) return SurfaceKind::kConeOrange;
  if (name.starts_with("cone_blue")) return SurfaceKind::kConeBlue;
  if (name.starts_with("cone_yellow")) return SurfaceKind::kConeYellow;
  if (type == mjGEOM_PLANE || type == mjGEOM_HFIELD) return SurfaceKind::kGround;
  if (name == "ground" || name.starts_with("ground_")) return SurfaceKind::kGround;
  return SurfaceKind::kOther;
}

float reflectivity_of(SurfaceKind kind) {
  switch (kind) {
    case SurfaceKind::kGround:
      return 0.15f;  // asphalt
    case SurfaceKind::kConeBlue:
      return 0.3f;
    case SurfaceKind::kConeYellow:
      return 0.7f;
    case SurfaceKind::kConeOrange:
    case SurfaceKind::kConeBigOrange:
      return 0.6f;
    case SurfaceKind::kOther:
      break;
  }
  return 0.4f;
}

using geometry::closest_on_triangle;

}  // namespace

float SurfaceInfo::reflectivity_at(double z) const {
  constexpr float kWhiteStripe = 1.0f, kBlackStripe = 0.05f;
  if (kind == SurfaceKind::kGround || kind == SurfaceKind::kOther || !(z_max > z_min))
    return reflectivity;
  const double h = (z - z_min) / (z_max - z_min);
  const bool middle_band = h >= 0.40 && h <= 0.65;
  switch (kind) {
    case SurfaceKind::kConeBlue:
    case SurfaceKind::kConeOrange:
      return middle_band ? kWhiteStripe : reflectivity;
    case SurfaceKind::kConeYellow:
      return middle_band ? kBlackStripe : reflectivity;
    case SurfaceKind::kConeBigOrange:
      return (h >= 0.30 && h <= 0.45) || (h >= 0.60 && h <= 0.75) ? kWhiteStripe : reflectivity;
    default:
      return reflectivity;
  }
}

/// One Embree geometry: triangles (world coordinates) or an analytic primitive in its frame.
struct Geometry {
  Shape shape = Shape::kTriangles;
  std::vector<float> vertices;                      // x, y, z (+1 pad) per vertex, world frame
  std::vector<unsigned> indices;                    // 3 per triangle
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world <- local (analytic shapes)
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.0, half_height = 0.0;

  // Smallest t in [t_min, t_max] where the local ray o + t d meets the primitive; local normal.
  bool intersect_local(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                       double t_max, double& t_hit, Eigen::Vector3d& n) const {
    bool found = false;
    auto consider = [&](double t, const Eigen::Vector3d& normal) {
      if (t >= t_min && t <= t_max && (!found || t < t_hit)) {
        t_hit = t;
        n = normal;
        found = true;
      }
    };
    auto sphere_at = [&](const Eigen::Vector3d& c) {
      const Eigen::Vector3d oc = o - c;
      const double a = d.squaredNorm(), b = oc.dot(d), cc = oc.squaredNorm() - radius * radius;
      const double disc = b * b - a * cc;
      if (disc < 0) return;
      const double s = std::sqrt(disc);
      for (double t : {(-b - s) / a, (-b + s) / a}) {
        const Eigen::Vector3d q = o + t * d;
        if (shape == Shape::kCapsule && std::abs(q.z()) < half_height) continue;  // lateral part
        if (shape == Shape::kCapsule && (q.z() - c.z()) * c.z() < 0) continue;    // other half
        consider(t, (q - c) / radius);
      }
    };
    if (shape == Shape::kSphere) {
      sphere_at(Eigen::Vector3d::Zero());
      return found;
    }
    // Lateral surface of the cylinder x^2 + y^2 = r^2, |z| <= h.
    const double a = d.x() * d.x() + d.y() * d.y();
    if (a > 0) {
      const double b = o.x() * d.x() + o.y() * d.y();
      const double c = o.x() * o.x() + o.y() * o.y() - radius * radius;
      const double disc = b * b - a * c;
      if (disc >= 0) {
        const double s = std::sqrt(disc);
        for (double t : {(-b - s) / a, (-b + s) / a}) {
          const Eigen::Vector3d q = o + t * d;
          if (std::abs(q.z()) <= half_height)
            consider(t, Eigen::Vector3d(q.x(), q.y(), 0) / radius);
        }
      }
    }
    if (shape == Shape::kCylinder) {
      if (d.z() != 0) {
        for (double zc : {-half_height, half_height}) {
          const double t = (zc - o.z()) / d.z();
          const Eigen::Vector3d q = o + t * d;
          if (q.x() * q.x() + q.y() * q.y() <= radius * radius)
            consider(t, Eigen::Vector3d(0, 0, zc > 0 ? 1 : -1));
        }
      }
    } else {  // capsule end caps
      sphere_at(Eigen::Vector3d(0, 0, half_height));
      sphere_at(Eigen::Vector3d(0, 0, -half_height));
    }
    return found;
  }

  // Distance from a local point to the primitive's surface.
  double distance_local(const Eigen::Vector3d& p) const {
    switch (shape) {
      case Shape::kSphere:
        return std::abs(p.norm() - radius);
      case Shape::kCapsule: {
        const Eigen::Vector3d axis_point(0, 0, std::clamp(p.z(), -half_height, half_height));
        return std::abs((p - axis_point).norm() - radius);
      }
      case Shape::kCylinder: {
        const double rho = std::hypot(p.x(), p.y());
        const double dr = rho - radius, dz = std::abs(p.z()) - half_height;
        if (dr <= 0 && dz <= 0) return std::min(-dr, -dz);
        return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
      }
      case Shape::kTriangles:
      case Shape::kHeightField:
        break;
    }
    return std::numeric_limits<double>::infinity();
  }

  double bounding_radius() const { return radius + half_height; }

  // Height field, in the geom's frame (MuJoCo's layout): sample (r, c) at
  // x = dx c - sx, y = dy r - sy, z = sz data[r cols + c]; each cell split by its diagonal
  // (r, c)-(r + 1, c + 1), as MuJoCo's height-field collision does. Embree primitives are tiles
  // of kTile x kTile cells (their bounds hold the tile's height range).
  static constexpr int kTile = 16;
  int rows = 0, cols = 0, tiles_x = 0, tiles_y = 0;
  double dx = 0, dy = 0, sx = 0, sy = 0, sz = 0;
  std::vector<float> heights;               // sz * data, m
  std::vector<float> tile_zmin, tile_zmax;  // m, per tile

  Eigen::Vector3d sample(int r, int c) const {
    return {dx * c - sx, dy * r - sy, double(heights[std::size_t(r) * cols + c])};
  }
  void tile_cells(unsigned tile, int& c0, int& c1, int& r0, int& r1) const {
    c0 = int(tile % unsigned(tiles_x)) * kTile;
    r0 = int(tile / unsigned(tiles_x)) * kTile;
    c1 = std::min(c0 + kTile, cols - 1);
    r1 = std::min(r0 + kTile, rows - 1);
  }
  /// Height of the triangulated surface at local (x, y) inside the field.
  std::optional<double> height_local(double x, double y) const {
    const double u = (x + sx) / dx, v = (y + sy) / dy;
    if (u < 0 || v < 0 || u > cols - 1 || v > rows - 1) return std::nullopt;
    const int c = std::clamp(int(u), 0, cols - 2), r = std::clamp(int(v), 0, rows - 2);
    const double fu = u - c, fv = v - r;
    const double z00 = sample(r, c).z(), z11 = sample(r + 1, c + 1).z();
    if (fu >= fv)
      return z00 + fu * (sample(r, c + 1).z() - z00) + fv * (z11 - sample(r, c + 1).z());
    return z00 + fv * (sample(r + 1, c).z() - z00) + fu * (z11 - sample(r + 1, c).z());
  }

  /// Closest hit of the local ray o + t d, t in [t_min, t_max], with the tile's triangles: walks
  /// the tile's cells along the ray (Amanatides & Woo 1987) and tests the two triangles of each
  /// (Moller & Trumbore 1997), front to back.
  bool intersect_tile(unsigned tile, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                      double t_min, double t_max, double& t_hit, Eigen::Vector3d& n) const {
    int c0, c1, r0, r1;
    tile_cells(tile, c0, c1, r0, r1);
    const Eigen::Vector3d lo(dx * c0 - sx, dy * r0 - sy, tile_zmin[tile]);
    const Eigen::Vector3d hi(dx * c1 - sx, dy * r1 - sy, tile_zmax[tile]);
    double ta = t_min, tb = t_max;
    for (int k = 0; k < 3; ++k) {  // slabs
      if (std::abs(d[k]) < 1e-300) {
        if (o[k] < lo[k] || o[k] > hi[k]) return false;
        continue;
      }
      double t0 = (lo[k] - o[k]) / d[k], t1 = (hi[k] - o[k]) / d[k];
      if (t0 > t1) std::swap(t0, t1);
      ta = std::max(ta, t0), tb = std::min(tb, t1);
      if (ta > tb) return false;
    }
    const Eigen::Vector3d p = o + ta * d;
    int c = std::clamp(int(std::floor((p.x() + sx) / dx)), c0, c1 - 1);
    int r = std::clamp(int(std::floor((p.y() + sy) / dy)), r0, r1 - 1);
    const int step_c = d.x() > 0 ? 1 : -1, step_r = d.y() > 0 ? 1 : -1;
    const double inf = std::numeric_limits<double>::infinity();
    const double delta_c = std::abs(d.x()) > 1e-300 ? dx / std::abs(d.x()) : inf;
    const double delta_r = std::abs(d.y()) > 1e-300 ? dy / std::abs(d.y()) : inf;
    double next_c = delta_c == inf ? inf : ((dx * (c + (step_c > 0)) - sx) - o.x()) / d.x();
    double next_r = delta_r == inf ? inf : ((dy * (r + (step_r > 0)) - sy) - o.y()) / d.y();
    double t_cur = ta;
    while (true) {
      const double t_next = std::min({next_c, next_r, tb});
      // The ray's height range over this cell against the cell's.
      const double za = o.z() + t_cur * d.z(), zb = o.z() + t_next * d.z();
      const Eigen::Vector3d a = sample(r, c), b = sample(r, c + 1), cc = sample(r + 1, c + 1),
                            dd = sample(r + 1, c);
      const double cell_lo = std::min({a.z(), b.z(), cc.z(), dd.z()});
      const double cell_hi = std::max({a.z(), b.z(), cc.z(), dd.z()});
      if (std::min(za, zb) <= cell_hi + 1e-9 && std::max(za, zb) >= cell_lo - 1e-9) {
        bool found = false;
        for (const auto& [v1, v2] : {std::pair{b, cc}, std::pair{cc, dd}}) {
          const Eigen::Vector3d e1 = v1 - a, e2 = v2 - a;
          const Eigen::Vector3d pv = d.cross(e2);
          const double det = e1.dot(pv);
          if (std::abs(det) < 1e-300) continue;
          const Eigen::Vector3d tv = o - a;
          const double u = tv.dot(pv) / det;
          if (u < -1e-9 || u > 1 + 1e-9) continue;
          const Eigen::Vector3d qv = tv.cross(e1);
          const double v = d.dot(qv) / det;
          if (v < -1e-9 || u + v > 1 + 1e-9) continue;
          const double t = e2.dot(qv) / det;
          if (t < t_min || t > t_max || (found && t >= t_hit)) continue;
          t_hit = t;
          n = e1.cross(e2).normalized();
          found = true;
        }
        if (found) return true;
      }
      if (t_next >= tb) return false;
      if (next_c < next_r) {
        c += step_c;
        t_cur = next_c;
        next_c += delta_c;
      } else {
        r += step_r;
        t_cur = next_r;
        next_r += delta_r;
      }
      if (c < c0 || c >= c1 || r < r0 || r >= r1) return false;
    }
  }

  /// Distance from local point p to the tile's triangles, if below `best` (cells whose column
  /// of space is farther are skipped).
  double tile_distance(unsigned tile, const Eigen::Vector3d& p, double best) const;
};

double Geometry::tile_distance(unsigned tile, const Eigen::Vector3d& p, double best) const {
  int c0, c1, r0, r1;
  tile_cells(tile, c0, c1, r0, r1);
  // Cells within `best` of p in x and y (the whole tile while nothing is known).
  auto index = [](double v, int lo, int hi) {
    return int(std::clamp(std::floor(v), double(lo), double(hi)));
  };
  const double reach = std::isfinite(best) ? best : 1e30;
  const int ca = index((p.x() - reach + sx) / dx, c0, c1 - 1);
  const int cb = index((p.x() + reach + sx) / dx, c0, c1 - 1);
  const int ra = index((p.y() - reach + sy) / dy, r0, r1 - 1);
  const int rb = index((p.y() + reach + sy) / dy, r0, r1 - 1);
  for (int r = ra; r <= rb; ++r) {
    for (int c = ca; c <= cb; ++c) {
      const Eigen::Vector3d a = sample(r, c), b = sample(r, c + 1), cc = sample(r + 1, c + 1),
                            dd = sample(r + 1, c);
      const double gx = std::max({a.x() - p.x(), 0.0, p.x() - b.x()});
      const double gy = std::max({a.y() - p.y(), 0.0, p.y() - dd.y()});
      const double gz = std::max({std::min({a.z(), b.z(), cc.z(), dd.z()}) - p.z(), 0.0,
                                  p.z() - std::max({a.z(), b.z(), cc.z(), dd.z()})});
      if (gx * gx + gy * gy + gz * gz >= best * best) continue;
      best = std::min(best, (closest_on_triangle(p, a, b, cc) - p).norm());
      best = std::min(best, (closest_on_triangle(p, a, cc, dd) - p).norm());
    }
  }
  return best;
}

struct EmbreeScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<SurfaceInfo> surfaces;
  std::vector<Geometry> geometries;     // parallel to surfaces (index = Embree geomID)
  std::vector<unsigned> height_fields;  // their geometry ids
  std::size_t triangles = 0;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  void add_triangles(Geometry&& g, SurfaceInfo&& info) {
    const unsigned id = unsigned(geometries.size());
    info.z_min = std::numeric_limits<float>::infinity();
    info.z_max = -std::numeric_limits<float>::infinity();
    for (std::size_t k = 2; k < g.vertices.size(); k += 4) {
      info.z_min = std::min(info.z_min, g.vertices[k]);
      info.z_max = std::max(info.z_max, g.vertices[k]);
    }
    geometries.push_back(std::move(g));
    surfaces.push_back(std::move(info));
    Geometry& geo = geometries.back();
    RTCGeometry rg = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(rg, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                               geo.vertices.data(), 0, 4 * sizeof(float), geo.vertices.size() / 4);
    rtcSetSharedGeometryBuffer(rg, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, geo.indices.data(),
                               0, 3 * sizeof(unsigned), geo.indices.size() / 3);
    rtcSetGeometryMask(rg, 0xFFFFFFFFu);
    rtcCommitGeometry(rg);
    rtcAttachGeometryByID(scene, rg, id);
    rtcReleaseGeometry(rg);
    triangles += geo.indices.size() / 3;
  }

  void add_analytic(Geometry&& g, SurfaceInfo&& info);
  void add_height_field(Geometry&& g, SurfaceInfo&& info);
  /// geometries[id] as an Embree user geometry of `primitives` primitives (our callbacks).
  void attach_user(unsigned id, unsigned primitives, RTCBoundsFunction bounds,
                   RTCIntersectFunctionN intersect, RTCOccludedFunctionN occluded);
};

namespace {

void bounds_callback(const RTCBoundsFunctionArguments* args) {
  const auto* g = static_cast<const Geometry*>(args->geometryUserPtr);
  const double r = g->bounding_radius();
  args->bounds_o->lower_x = float(g->center.x() - r) - 1e-4f;
  args->bounds_o->lower_y = float(g->center.y() - r) - 1e-4f;
  args->bounds_o->lower_z = float(g->center.z() - r) - 1e-4f;
  args->bounds_o->upper_x = float(g->center.x() + r) + 1e-4f;
  args->bounds_o->upper_y = float(g->center.y() + r) + 1e-4f;
  args->bounds_o->upper_z = float(g->center.z() + r) + 1e-4f;
}

// Height field tiles: bounds of a tile's box in the world, ray queries in the local frame.
void hfield_bounds_callback(const RTCBoundsFunctionArguments* args) {
  const auto* g = static_cast<const Geometry*>(args->geometryUserPtr);
  int c0, c1, r0, r1;
  g->tile_cells(args->primID, c0, c1, r0, r1);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d local(g->dx * (k & 1 ? c1 : c0) - g->sx,
                                g->dy * (k & 2 ? r1 : r0) - g->sy,
                                k & 4 ? g->tile_zmax[args->primID] : g->tile_zmin[args->primID]);
    const Eigen::Vector3d w = g->center + g->R * local;
    lo = lo.cwiseMin(w), hi = hi.cwiseMax(w);
  }
  args->bounds_o->lower_x = float(lo.x()) - 1e-4f;
  args->bounds_o->lower_y = float(lo.y()) - 1e-4f;
  args->bounds_o->lower_z = float(lo.z()) - 1e-4f;
  args->bounds_o->upper_x = float(hi.x()) + 1e-4f;
  args->bounds_o->upper_y = float(hi.y()) + 1e-4f;
  args->bounds_o->upper_z = float(hi.z()) + 1e-4f;
}

// The user-geometry callbacks of both kinds of analytic geometry: each lane's ray taken into the
// geometry's frame and handed to `hit_local(geometry, primID, origin, direction, tnear, tfar, t,
// normal)`; a hit sets the lane's tfar and hit record (intersect) or marks it occluded.
template <class HitLocal>
void intersect_lanes(const RTCIntersectFunctionNArguments* args, HitLocal hit_local) {
  const auto* g = static_cast<const Geometry*>(args->geometryUserPtr);
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, args->N);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, args->N);
  const unsigned N = args->N;
  for (unsigned i = 0; i < N; ++i) {
    if (args->valid[i] != -1) continue;
    const Eigen::Vector3d o(RTCRayN_org_x(ray, N, i), RTCRayN_org_y(ray, N, i),
                            RTCRayN_org_z(ray, N, i));
    const Eigen::Vector3d d(RTCRayN_dir_x(ray, N, i), RTCRayN_dir_y(ray, N, i),
                            RTCRayN_dir_z(ray, N, i));
    double t = 0;
    Eigen::Vector3d n;
    if (!hit_local(*g, args->primID, g->R.transpose() * (o - g->center), g->R.transpose() * d,
                   RTCRayN_tnear(ray, N, i), RTCRayN_tfar(ray, N, i), t, n))
      continue;
    const Eigen::Vector3d nw = g->R * n;
    RTCRayN_tfar(ray, N, i) = float(t);
    RTCHitN_Ng_x(hit, N, i) = float(nw.x());
    RTCHitN_Ng_y(hit, N, i) = float(nw.y());
    RTCHitN_Ng_z(hit, N, i) = float(nw.z());
    RTCHitN_u(hit, N, i) = 0.f;
    RTCHitN_v(hit, N, i) = 0.f;
    RTCHitN_primID(hit, N, i) = args->primID;
    RTCHitN_geomID(hit, N, i) = args->geomID;
    RTCHitN_instID(hit, N, i, 0) = args->context->instID[0];
  }
}

template <class HitLocal>
void occluded_lanes(const RTCOccludedFunctionNArguments* args, HitLocal hit_local) {
  const auto* g = static_cast<const Geometry*>(args->geometryUserPtr);
  const unsigned N = args->N;
  for (unsigned i = 0; i < N; ++i) {
    if (args->valid[i] != -1) continue;
    const Eigen::Vector3d o(RTCRayN_org_x(args->ray, N, i), RTCRayN_org_y(args->ray, N, i),
                            RTCRayN_org_z(args->ray, N, i));
    const Eigen::Vector3d d(RTCRayN_dir_x(args->ray, N, i), RTCRayN_dir_y(args->ray, N, i),
                            RTCRayN_dir_z(args->ray, N, i));
    double t = 0;
    Eigen::Vector3d n;
    if (hit_local(*g, args->primID, g->R.transpose() * (o - g->center), g->R.transpose() * d,
                  RTCRayN_tnear(args->ray, N, i), RTCRayN_tfar(args->ray, N, i), t, n))
      RTCRayN_tfar(args->ray, N, i) = -std::numeric_limits<float>::infinity();
  }
}

// Primitives (spheres, boxes, cylinders, ...): one primitive per geometry. (Lambdas, not
// functions: each template instance inlines its own test on this per-ray path.)
constexpr auto primitive_hit = [](const Geometry& g, unsigned /*primID*/, const Eigen::Vector3d& o,
                                  const Eigen::Vector3d& d, double tnear, double tfar, double& t,
                                  Eigen::Vector3d& n) {
  return g.intersect_local(o, d, tnear, tfar, t, n);
};

// Height fields: one tile per primitive.
constexpr auto tile_hit = [](const Geometry& g, unsigned primID, const Eigen::Vector3d& o,
                             const Eigen::Vector3d& d, double tnear, double tfar, double& t,
                             Eigen::Vector3d& n) {
  return g.intersect_tile(primID, o, d, tnear, tfar, t, n);
};

void intersect_callback(const RTCIntersectFunctionNArguments* args) {
  intersect_lanes(args, primitive_hit);
}
void occluded_callback(const RTCOccludedFunctionNArguments* args) {
  occluded_lanes(args, primitive_hit);
}
void hfield_intersect_callback(const RTCIntersectFunctionNArguments* args) {
  intersect_lanes(args, tile_hit);
}
void hfield_occluded_callback(const RTCOccludedFunctionNArguments* args) {
  occluded_lanes(args, tile_hit);
}

struct PointQueryState {
  const EmbreeScene::Impl* impl;
  Eigen::Vector3d p;
  double best = std::numeric_limits<double>::infinity();
};

bool point_query_callback(RTCPointQueryFunctionArguments* args) {
  auto* state = static_cast<PointQueryState*>(args->userPtr);
  const Geometry& g = state->impl->geometries[args->geomID];
  const Eigen::Vector3d& p = state->p;
  double d;
  if (g.shape == Shape::kTriangles) {
    const unsigned* tri = &g.indices[3 * args->primID];
    auto vertex = [&](unsigned k) {
      return Eigen::Vector3d(g.vertices[4 * k], g.vertices[4 * k + 1], g.vertices[4 * k + 2]);
    };
    d = (closest_on_triangle(p, vertex(tri[0]), vertex(tri[1]), vertex(tri[2])) - p).norm();
  } else if (g.shape == Shape::kHeightField) {
    d = g.tile_distance(args->primID, g.R.transpose() * (p - g.center), state->best);
  } else {
    d = g.distance_local(g.R.transpose() * (p - g.center));
  }
  if (d < state->best) {
    state->best = d;
    args->query->radius = float(d) * (1.f + 1e-6f) + 1e-6f;  // never prune the exact closest
    return true;
  }
  return false;
}

}  // namespace

void EmbreeScene::Impl::attach_user(unsigned id, unsigned primitives, RTCBoundsFunction bounds,
                                    RTCIntersectFunctionN intersect,
                                    RTCOccludedFunctionN occluded) {
  RTCGeometry rg = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(rg, primitives);
  rtcSetGeometryUserData(rg, &geometries[id]);
  rtcSetGeometryBoundsFunction(rg, bounds, nullptr);
  rtcSetGeometryIntersectFunction(rg, intersect);
  rtcSetGeometryOccludedFunction(rg, occluded);
  rtcSetGeometryPointQueryFunction(rg, point_query_callback);
  rtcSetGeometryMask(rg, 0xFFFFFFFFu);
  rtcCommitGeometry(rg);
  rtcAttachGeometryByID(scene, rg, id);
  rtcReleaseGeometry(rg);
}

void EmbreeScene::Impl::add_analytic(Geometry&& g, SurfaceInfo&& info) {
  const unsigned id = unsigned(geometries.size());
  // Vertical extent of the (possibly tilted) primitive.
  const double half_z =
      g.shape == Shape::kSphere
          ? g.radius
          : std::abs(g.R(2, 2)) * (g.half_height + (g.shape == Shape::kCapsule ? g.radius : 0)) +
                std::hypot(g.R(2, 0), g.R(2, 1)) * g.radius;
  info.z_min = float(g.center.z() - half_z);
  info.z_max = float(g.center.z() + half_z);
  geometries.push_back(std::move(g));
  surfaces.push_back(std::move(info));
  attach_user(id, 1, bounds_callback, intersect_callback, occluded_callback);
}

void EmbreeScene::Impl::add_height_field(Geometry&& g, SurfaceInfo&& info) {
  const unsigned id = unsigned(geometries.size());
  g.tiles_x = (g.cols - 1 + Geometry::kTile - 1) / Geometry::kTile;
  g.tiles_y = (g.rows - 1 + Geometry::kTile - 1) / Geometry::kTile;
  const unsigned n_tiles = unsigned(g.tiles_x * g.tiles_y);
  g.tile_zmin.assign(n_tiles, std::numeric_limits<float>::infinity());
  g.tile_zmax.assign(n_tiles, -std::numeric_limits<float>::infinity());
  for (unsigned t = 0; t < n_tiles; ++t) {
    int c0, c1, r0, r1;
    g.tile_cells(t, c0, c1, r0, r1);
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) {
        const float z = g.heights[std::size_t(r) * g.cols + c];
        g.tile_zmin[t] = std::min(g.tile_zmin[t], z);
        g.tile_zmax[t] = std::max(g.tile_zmax[t], z);
      }
    }
  }
  const auto [lo, hi] = std::minmax_element(g.heights.begin(), g.heights.end());
  info.z_min = float(g.center.z() + *lo);  // (an untilted field: z is the world's)
  info.z_max = float(g.center.z() + *hi);
  triangles += 2 * std::size_t(g.rows - 1) * std::size_t(g.cols - 1);
  geometries.push_back(std::move(g));
  surfaces.push_back(std::move(info));
  height_fields.push_back(id);
  attach_user(id, n_tiles, hfield_bounds_callback, hfield_intersect_callback,
              hfield_occluded_callback);
}

EmbreeScene::EmbreeScene(const mjModel* m, const EmbreeSceneConfig& config)
    : impl_(std::make_unique<Impl>()) {
  if (!m) throw std::invalid_argument("EmbreeScene: null mjModel");
  if (!(config.plane_half_size > 0))
    throw std::invalid_argument("EmbreeSceneConfig.plane_half_size must be > 0");
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device) throw std::runtime_error("EmbreeScene: rtcNewDevice failed");
  impl_->scene = rtcNewScene(impl_->device);
  // Static scene: spend build time on a better BVH (spatial splits cut the huge ground quad).
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  // Default (non-robust) traversal: the closed-room tests show no ray leaking through edges,
  // and RTC_SCENE_FLAG_ROBUST costs throughput.

  // World poses of the static geoms from the model's reference configuration.
  mjData* d = mj_makeData(m);
  mj_kinematics(m, d);
  // Geometry vectors must not reallocate once Embree holds pointers into them.
  impl_->geometries.reserve(std::size_t(m->ngeom));
  for (int gi = 0; gi < m->ngeom; ++gi) {
    if (m->body_weldid[m->geom_bodyid[gi]] != 0) continue;   // moves with a joint
    if (m->body_mocapid[m->geom_bodyid[gi]] >= 0) continue;  // moved by script (MovingBodies)
    if (std::find(config.excluded_groups.begin(), config.excluded_groups.end(),
                  m->geom_group[gi]) != config.excluded_groups.end())
      continue;
    if (!config.include_visual_only && m->geom_contype[gi] == 0 && m->geom_conaffinity[gi] == 0)
      continue;

    const char* raw_name = mj_id2name(m, mjOBJ_GEOM, gi);
    SurfaceInfo info;
    info.mj_geom = gi;
    info.name = raw_name ? raw_name : "";
    info.kind = kind_from_name(info.name, m->geom_type[gi]);
    info.reflectivity = reflectivity_of(info.kind);
    const std::string label =
        "geom " + std::to_string(gi) + (info.name.empty() ? "" : " '" + info.name + "'");

    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = d->geom_xmat[9 * gi + 3 * r + c];
    const Eigen::Vector3d pos(d->geom_xpos[3 * gi], d->geom_xpos[3 * gi + 1],
                              d->geom_xpos[3 * gi + 2]);
    const double* size = m->geom_size + 3 * gi;

    Geometry g;
    g.R = R;
    g.center = pos;
    auto push_vertex = [&](const Eigen::Vector3d& local) {
      const Eigen::Vector3d w = pos + R * local;
      g.vertices.insert(g.vertices.end(), {float(w.x()), float(w.y()), float(w.z()), 0.f});
    };
    switch (m->geom_type[gi]) {
      case mjGEOM_PLANE: {
        const double hx = size[0] > 0 ? size[0] : config.plane_half_size;
        const double hy = size[1] > 0 ? size[1] : config.plane_half_size;
        for (auto [x, y] : {std::pair{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}})
          push_vertex({x, y, 0});
        g.indices = {0, 1, 2, 0, 2, 3};
        impl_->add_triangles(std::move(g), std::move(info));
        break;
      }
      case mjGEOM_BOX: {
        for (int k = 0; k < 8; ++k)
          push_vertex(
              {k & 1 ? size[0] : -size[0], k & 2 ? size[1] : -size[1], k & 4 ? size[2] : -size[2]});
        // Two triangles per face (outward winding does not matter for ray casting).
        g.indices = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                     2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
        impl_->add_triangles(std::move(g), std::move(info));
        break;
      }
      case mjGEOM_MESH: {
        const int mesh = m->geom_dataid[gi];
        const int vadr = m->mesh_vertadr[mesh], nv = m->mesh_vertnum[mesh];
        const int fadr = m->mesh_faceadr[mesh], nf = m->mesh_facenum[mesh];
        for (int v = 0; v < nv; ++v) {
          const float* mv = m->mesh_vert + 3 * (vadr + v);
          push_vertex({mv[0], mv[1], mv[2]});
        }
        for (int f = 0; f < nf; ++f)
          for (int k = 0; k < 3; ++k)
            g.indices.push_back(unsigned(m->mesh_face[3 * (fadr + f) + k]));
        impl_->add_triangles(std::move(g), std::move(info));
        break;
      }
      case mjGEOM_SPHERE:
        g.shape = Shape::kSphere;
        g.radius = size[0];
        impl_->add_analytic(std::move(g), std::move(info));
        break;
      case mjGEOM_CYLINDER:
      case mjGEOM_CAPSULE:
        g.shape = m->geom_type[gi] == mjGEOM_CYLINDER ? Shape::kCylinder : Shape::kCapsule;
        g.radius = size[0];
        g.half_height = size[1];
        impl_->add_analytic(std::move(g), std::move(info));
        break;
      case mjGEOM_HFIELD: {
        const int h = m->geom_dataid[gi];
        const mjtNum* hs = m->hfield_size + 4 * h;
        g.shape = Shape::kHeightField;
        g.rows = m->hfield_nrow[h];
        g.cols = m->hfield_ncol[h];
        g.sx = hs[0], g.sy = hs[1], g.sz = hs[2];
        g.dx = 2 * hs[0] / (g.cols - 1);
        g.dy = 2 * hs[1] / (g.rows - 1);
        const float* data = m->hfield_data + m->hfield_adr[h];
        g.heights.resize(std::size_t(g.rows) * std::size_t(g.cols));
        for (std::size_t k = 0; k < g.heights.size(); ++k) g.heights[k] = float(hs[2] * data[k]);
        impl_->add_height_field(std::move(g), std::move(info));
        break;
      }
      default:
        mj_deleteData(d);
        throw std::invalid_argument(
            "EmbreeScene: " + label + " has an unsupported type (" +
            std::to_string(m->geom_type[gi]) +
            "; supported: plane, box, mesh, sphere, cylinder, capsule, height field)");
    }
  }
  mj_deleteData(d);
  rtcCommitScene(impl_->scene);
}

EmbreeScene::~EmbreeScene() = default;

RayHit EmbreeScene::intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                              double max_range) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  const Eigen::Vector3d u = direction.normalized();
  rh.ray.org_x = float(origin.x());
  rh.ray.org_y = float(origin.y());
  rh.ray.org_z = float(origin.z());
  rh.ray.dir_x = float(u.x());
  rh.ray.dir_y = float(u.y());
  rh.ray.dir_z = float(u.z());
  rh.ray.tnear = 0.f;
  rh.ray.tfar = float(std::min(max_range, 1e30));
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.time = 0.f;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  RayHit out;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  out.hit = true;
  out.range = rh.ray.tfar;
  out.normal = Eigen::Vector3d(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
  out.geom = rh.hit.geomID;
  return out;
}

double EmbreeScene::distance_to_surface(const Eigen::Vector3d& p) const {
  alignas(16) RTCPointQuery query;
  query.x = float(p.x());
  query.y = float(p.y());
  query.z = float(p.z());
  query.time = 0.f;
  query.radius = std::numeric_limits<float>::infinity();
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  PointQueryState state{impl_.get(), p};
  // Over a height field the vertical drop to its surface bounds the distance: the query then
  // only visits the tiles near the point.
  for (unsigned id : impl_->height_fields) {
    const Geometry& g = impl_->geometries[id];
    const Eigen::Vector3d local = g.R.transpose() * (p - g.center);
    if (const std::optional<double> h = g.height_local(local.x(), local.y())) {
      state.best = std::min(state.best, std::abs(local.z() - *h));
    }
  }
  if (std::isfinite(state.best)) query.radius = float(state.best) * (1.f + 1e-6f) + 1e-6f;
  rtcPointQuery(impl_->scene, &query, &context, point_query_callback, &state);
  return state.best;
}

const std::vector<SurfaceInfo>& EmbreeScene::surfaces() const {
  return impl_->surfaces;
}
std::size_t EmbreeScene::triangle_count() const {
  return impl_->triangles;
}
void* EmbreeScene::rtc_scene() const {
  return impl_->scene;
}

}  // namespace limo::sim::sensors
