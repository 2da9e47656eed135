#include "limo/sim/world/actors.hpp"

#include <cmath>
#include <stdexcept>

#include <mujoco/mujoco.h>

#include "limo/sim/world/road.hpp"

namespace limo::sim::world {

void ActorSpec::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("actor: " + what); };
  if (!std::isfinite(s)) fail("s must be finite");
  if (!std::isfinite(lateral)) fail("lateral must be finite");
  if (!(speed >= 0.0 && speed < 100.0)) fail("speed must be in [0, 100) m/s");
  if (kind == ActorKind::kMarshal && !(span > 0.0 && span < 1000.0))
    fail("span must be in (0, 1000) m for a marshal");
  if (!(start_time >= 0.0) || !std::isfinite(start_time)) fail("start_time must be >= 0 s");
}

std::vector<ActorGeom> actor_geoms(ActorKind kind) {
  using T = ActorGeom::Type;
  // A cylinder's axis is its z: turned onto y for a wheel.
  const Eigen::Quaterniond axle(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond level = Eigen::Quaterniond::Identity();  // ({} would not initialise)
  std::vector<ActorGeom> g;
  if (kind == ActorKind::kCar) {
    const std::string paint = "paint", black = "black";
    g.push_back({T::kBox, {1.2, 0.3, 0.25}, {0.05, 0, 0.4}, level, paint});     // monocoque
    g.push_back({T::kBox, {0.45, 0.62, 0.16}, {-0.3, 0, 0.32}, level, paint});  // side pods
    g.push_back({T::kBox, {0.2, 0.7, 0.04}, {1.25, 0, 0.1}, level, black});     // front wing
    g.push_back({T::kBox, {0.2, 0.5, 0.18}, {-1.25, 0, 1.0}, level, black});    // rear wing
    for (const double x : {0.77, -0.77}) {
      for (const double y : {0.6, -0.6}) {
        g.push_back({T::kCylinder, {0.23, 0.1, 0}, {x, y, 0.23}, axle, black});  // tyres
      }
    }
  } else {
    const std::string vest = "vest", skin = "skin";
    g.push_back({T::kCapsule, {0.18, 0.59, 0}, {0, 0, 0.95}, level, vest});  // legs and trunk
    g.push_back({T::kSphere, {0.11, 0, 0}, {0, 0, 1.64}, level, skin});      // head, top at 1.75
  }
  return g;
}

const char* actor_rgba(const std::string& material) {
  if (material == "paint") return "0.8 0.1 0.1 1";
  if (material == "black") return "0.1 0.1 0.1 1";
  if (material == "vest") return "1 0.55 0 1";
  return "0.8 0.65 0.55 1";  // skin
}

std::string actor_body_name(const ActorSpec& spec, std::size_t i) {
  return std::string("actor_") + (spec.kind == ActorKind::kCar ? "car_" : "marshal_") +
         std::to_string(i);
}

ActorPaths::ActorPaths(std::vector<ActorSpec> specs, const Track& track, const Road* road)
    : specs_(std::move(specs)), centreline_(track.centreline()), road_(road) {
  for (const ActorSpec& s : specs_) s.validate();
  if (!specs_.empty() && centreline_.length() <= 0.0) {
    throw std::invalid_argument("actors need a track with a centreline");
  }
}

Eigen::Isometry3d ActorPaths::pose(std::size_t i, double t) const {
  const ActorSpec& a = specs_.at(i);
  const double moving = std::max(0.0, t - a.start_time);
  // Heading from the centreline's chord over +-0.5 m (its tangent jumps at the vertices).
  auto direction = [this](double s) {
    const Eigen::Vector2d d = centreline_.point_at(s + 0.5) - centreline_.point_at(s - 0.5);
    return d.norm() > 1e-9 ? Eigen::Vector2d(d.normalized()) : Eigen::Vector2d::UnitX();
  };
  Eigen::Vector2d xy;
  Eigen::Vector2d heading;
  if (a.kind == ActorKind::kCar) {
    const double s = a.s + a.speed * moving;
    heading = direction(s);
    xy = centreline_.point_at(s) + a.lateral * Eigen::Vector2d(-heading.y(), heading.x());
  } else {
    const Eigen::Vector2d u = direction(a.s);
    const Eigen::Vector2d base =
        centreline_.point_at(a.s) + a.lateral * Eigen::Vector2d(-u.y(), u.x());
    // Back and forth over [0, span]: a triangle wave of the distance walked.
    const double walked = std::fmod(a.speed * moving, 2.0 * a.span);
    const bool out = walked <= a.span;
    xy = base + (out ? walked : 2.0 * a.span - walked) * u;
    heading = out ? u : Eigen::Vector2d(-u);
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(std::atan2(heading.y(), heading.x()), Eigen::Vector3d::UnitZ())
                   .toRotationMatrix();
  T.translation() << xy.x(), xy.y(), road_ ? road_->height_at(xy) : 0.0;
  return T;
}

std::vector<Eigen::Isometry3d> ActorPaths::poses(double t) const {
  std::vector<Eigen::Isometry3d> out;
  out.reserve(specs_.size());
  for (std::size_t i = 0; i < specs_.size(); ++i) out.push_back(pose(i, t));
  return out;
}

std::vector<int> actor_mocap_ids(const mjModel* model, const ActorPaths& paths) {
  std::vector<int> ids;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const std::string name = actor_body_name(paths.specs()[i], i);
    const int body = mj_name2id(model, mjOBJ_BODY, name.c_str());
    if (body < 0 || model->body_mocapid[body] < 0) {
      throw MujocoError("the model has no mocap body '" + name + "'");
    }
    ids.push_back(model->body_mocapid[body]);
  }
  return ids;
}

void pose_actor_bodies(mjData* data, const std::vector<int>& mocap, const ActorPaths& paths,
                       double t) {
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const Eigen::Isometry3d T = paths.pose(i, t);
    const Eigen::Quaterniond q(T.linear());
    mjtNum* pos = data->mocap_pos + 3 * mocap[i];
    mjtNum* quat = data->mocap_quat + 4 * mocap[i];
    for (int k = 0; k < 3; ++k) pos[k] = T.translation()[k];
    quat[0] = q.w(), quat[1] = q.x(), quat[2] = q.y(), quat[3] = q.z();
  }
}

}  // namespace limo::sim::world
