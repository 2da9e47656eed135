#include "limo/sim/sensors/moving_bodies.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <mujoco/mujoco.h>

namespace limo::sim::sensors {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct LocalHit {
  double t = kInf;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
};

void keep(LocalHit& best, double t, const Eigen::Vector3d& n, double t_max) {
  if (t > 1e-9 && t <= t_max && t < best.t) best = {t, n};
}

// Sphere of radius r about c: the entry point (a ray starting inside sees none).
void sphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c, double r,
            double t_max, LocalHit& best) {
  const Eigen::Vector3d oc = o - c;
  const double b = oc.dot(d), q = oc.squaredNorm() - r * r;
  if (q <= 0.0) return;
  const double disc = b * b - q;
  if (disc < 0.0) return;
  const double t = -b - std::sqrt(disc);
  keep(best, t, (oc + t * d) / r, t_max);
}

// The side of the cylinder x^2 + y^2 = r^2 between z = -h and h (entry point).
void cylinder_side(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double h,
                   double t_max, LocalHit& best) {
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a < 1e-18) return;
  const double b = o.x() * d.x() + o.y() * d.y();
  const double q = o.x() * o.x() + o.y() * o.y() - r * r;
  if (q <= 0.0) return;
  const double disc = b * b - a * q;
  if (disc < 0.0) return;
  const double t = (-b - std::sqrt(disc)) / a;
  const Eigen::Vector3d p = o + t * d;
  if (std::abs(p.z()) <= h) keep(best, t, Eigen::Vector3d(p.x() / r, p.y() / r, 0.0), t_max);
}

// The caps z = +-h of a cylinder of radius r, from outside.
void cylinder_caps(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double h,
                   double t_max, LocalHit& best) {
  if (std::abs(d.z()) < 1e-12) return;
  for (const double z : {h, -h}) {
    if ((o.z() - z) * (z > 0 ? 1 : -1) <= 0.0) continue;  // origin not on the cap's outer side
    const double t = (z - o.z()) / d.z();
    const Eigen::Vector3d p = o + t * d;
    if (p.x() * p.x() + p.y() * p.y() <= r * r) keep(best, t, {0, 0, z > 0 ? 1.0 : -1.0}, t_max);
  }
}

// Axis-aligned box of half-sizes s (slabs): the entry face.
void box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& s, double t_max,
         LocalHit& best) {
  double t0 = -kInf, t1 = kInf;
  int axis = -1;
  double sign = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (std::abs(o[k]) > s[k]) return;
      continue;
    }
    double a = (-s[k] - o[k]) / d[k], b = (s[k] - o[k]) / d[k];
    const double entry_sign = d[k] > 0 ? -1.0 : 1.0;
    if (a > b) std::swap(a, b);
    if (a > t0) {
      t0 = a;
      axis = k;
      sign = entry_sign;
    }
    t1 = std::min(t1, b);
  }
  if (axis < 0 || t0 > t1 || t0 <= 0.0) return;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[axis] = sign;
  keep(best, t0, n, t_max);
}

float reflectivity_of(const std::string& name) {
  const std::size_t at = name.rfind('_');
  const std::string material = at == std::string::npos ? "" : name.substr(at + 1);
  if (material == "paint") return 0.3f;
  if (material == "black") return 0.05f;
  if (material == "vest") return 0.6f;
  return 0.5f;  // skin, unnamed
}

}  // namespace

MovingBodies::MovingBodies(const mjModel* m) {
  for (int b = 1; b < m->nbody; ++b) {
    if (m->body_mocapid[b] < 0) continue;
    Body body;
    body.mj_body = b;
    const char* body_name = mj_id2name(m, mjOBJ_BODY, b);
    for (int g = m->body_geomadr[b]; g >= 0 && g < m->body_geomadr[b] + m->body_geomnum[b]; ++g) {
      const int type = m->geom_type[g];
      const char* geom_name = mj_id2name(m, mjOBJ_GEOM, g);
      const std::string name = geom_name ? geom_name : (body_name ? body_name : "");
      if (type != mjGEOM_BOX && type != mjGEOM_CYLINDER && type != mjGEOM_CAPSULE &&
          type != mjGEOM_SPHERE) {
        throw std::invalid_argument("MovingBodies: geom " + std::to_string(g) + " '" + name +
                                    "' of a mocap body is not a box, cylinder, capsule or sphere");
      }
      Geom geom;
      geom.type = type;
      geom.size =
          Eigen::Vector3d(m->geom_size[3 * g], m->geom_size[3 * g + 1], m->geom_size[3 * g + 2]);
      const mjtNum* q = m->geom_quat + 4 * g;
      geom.T_body = Eigen::Isometry3d::Identity();
      geom.T_body.linear() =
          Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
      geom.T_body.translation() =
          Eigen::Vector3d(m->geom_pos[3 * g], m->geom_pos[3 * g + 1], m->geom_pos[3 * g + 2]);
      geom.surface = surfaces_.size();
      SurfaceInfo info;
      info.mj_geom = g;
      info.name = name;
      info.kind = SurfaceKind::kOther;
      info.reflectivity = reflectivity_of(name);
      surfaces_.push_back(info);
      const double extent = type == mjGEOM_BOX ? geom.size.norm()
                            : type == mjGEOM_SPHERE
                                ? geom.size.x()
                                : std::hypot(geom.size.x(), geom.size.y()) +
                                      (type == mjGEOM_CAPSULE ? geom.size.x() : 0);
      body.radius = std::max(body.radius, geom.T_body.translation().norm() + extent);
      body.geoms.push_back(geom);
    }
    bodies_.push_back(std::move(body));
  }
}

void MovingBodies::set_motion(std::span<const Eigen::Isometry3d> at_a, double t_a,
                              std::span<const Eigen::Isometry3d> at_b, double t_b) {
  if (at_a.size() != bodies_.size() || at_b.size() != bodies_.size()) {
    throw std::invalid_argument("MovingBodies::set_motion: " + std::to_string(bodies_.size()) +
                                " bodies, poses given for " + std::to_string(at_a.size()) +
                                " and " + std::to_string(at_b.size()));
  }
  if (!(t_b >= t_a)) throw std::invalid_argument("MovingBodies::set_motion: t_b < t_a");
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    bodies_[i].motion = PoseMotion(t_a, t_b, at_a[i], at_b[i]);
  }
}

std::optional<MovingBodies::Hit> MovingBodies::intersect(const Eigen::Vector3d& origin,
                                                         const Eigen::Vector3d& direction, double t,
                                                         double max_range) const {
  std::optional<Hit> best;
  double t_max = max_range;
  for (const Body& body : bodies_) {
    // Cull by a sphere holding the body over the whole interval.
    const Eigen::Vector3d& c = body.motion.p_a;
    const double r = body.radius + (body.motion.p_b - c).norm();
    const Eigen::Vector3d oc = origin - c;
    const double b = oc.dot(direction);
    if (oc.squaredNorm() - b * b > r * r || -b - r > t_max || -b + r < 0.0) continue;
    const Eigen::Isometry3d T = body.motion.at(t);
    for (const Geom& g : body.geoms) {
      const Eigen::Isometry3d T_wg = T * g.T_body;
      const Eigen::Matrix3d Rt = T_wg.linear().transpose();
      const Eigen::Vector3d o = Rt * (origin - T_wg.translation());
      const Eigen::Vector3d d = Rt * direction;
      LocalHit h;
      switch (g.type) {
        case mjGEOM_BOX:
          box(o, d, g.size, t_max, h);
          break;
        case mjGEOM_SPHERE:
          sphere(o, d, Eigen::Vector3d::Zero(), g.size.x(), t_max, h);
          break;
        case mjGEOM_CYLINDER:
          cylinder_side(o, d, g.size.x(), g.size.y(), t_max, h);
          cylinder_caps(o, d, g.size.x(), g.size.y(), t_max, h);
          break;
        case mjGEOM_CAPSULE:
          cylinder_side(o, d, g.size.x(), g.size.y(), t_max, h);
          sphere(o, d, {0, 0, g.size.y()}, g.size.x(), t_max, h);
          sphere(o, d, {0, 0, -g.size.y()}, g.size.x(), t_max, h);
          break;
      }
      if (h.t < t_max) {
        t_max = h.t;
        best = Hit{h.t, T_wg.linear() * h.n, g.surface};
      }
    }
  }
  return best;
}

}  // namespace limo::sim::sensors
