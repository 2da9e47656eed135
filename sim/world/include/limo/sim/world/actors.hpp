// Moving actors: another car on the track and marshals walking at its edge, on scripted paths.
//
// They are MuJoCo mocap bodies (build_world_mjcf writes them, World moves them every step): they
// take part in no contact (contype = conaffinity = 0) and carry no dynamics, so their pose is an
// exact function of time that the LiDAR can evaluate at every ray's own firing time
// (sensors::MovingBodies). Their geoms are in geom group 3 (kGroupActors), out of the static
// Embree scene.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "limo/sim/world/mujoco_util.hpp"
#include "limo/sim/world/track.hpp"

namespace limo::sim::world {

class Road;

enum class ActorKind {
  kCar,      ///< a Formula Student car driving along the centreline
  kMarshal,  ///< a person walking back and forth along the track
};

/// One actor and its scripted path. Both kinds start at centreline arc length `s`, `lateral` m
/// to its left (negative: right). A car then drives along the centreline at `speed`, keeping
/// `lateral` (wrapping on closed tracks); a marshal walks back and forth over `span` m along the
/// centreline's direction at `s`, turning at both ends. Before `start_time` an actor stands.
struct ActorSpec {
  ActorKind kind = ActorKind::kCar;
  double s = 0.0;           ///< m, centreline arc length of the start (negative: before the line)
  double lateral = 0.0;     ///< m, offset to the left of the centreline
  double speed = 0.0;       ///< m/s, >= 0
  double span = 4.0;        ///< m, marshal: length of the walk (> 0); car: unused
  double start_time = 0.0;  ///< s of simulated time at which the motion starts
  void validate() const;    ///< throws std::invalid_argument naming the field
};

/// A primitive of an actor's body, in the actor frame (x forward, y left, z up, origin on the
/// ground under its centre), as MuJoCo geom type names it.
struct ActorGeom {
  enum class Type { kBox, kCylinder, kCapsule, kSphere };
  Type type = Type::kBox;
  /// MuJoCo's geom size: box half-sizes; cylinder / capsule radius and half-length (along the
  /// geom's z); sphere radius.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();             ///< m
  Eigen::Quaterniond quat = Eigen::Quaterniond::Identity();  ///< geom z = the axis
  /// paint, black (tyres, carbon wings), vest (a marshal's fluorescent fabric) or skin: the
  /// geom's name ends in it (`<body>_<k>_<material>`), for the LiDAR's reflectivity
  /// (sensors::MovingBodies) and the renderer's colour (actor_rgba).
  std::string material = "paint";
};

/// The MJCF rgba of a material of ActorGeom.
const char* actor_rgba(const std::string& material);

/// The body of each kind. The car: a Formula Student car's envelope (FS Rules 2024 T2.3: a
/// wheelbase of at least 1525 mm; the usual car is about 2.9 m long, 1.4 m wide, 1.2 m to the
/// top of the rear wing, on 16 inch tyres of ~0.46 m diameter): chassis, side pods, front and
/// rear wing, four wheels. The marshal: a 1.75 m adult (a trunk-and-legs capsule of 0.36 m
/// diameter, the shoulder breadth of an adult being ~0.4-0.45 m, and a head sphere).
std::vector<ActorGeom> actor_geoms(ActorKind kind);

/// Name of actor i's mocap body in the MJCF: `actor_<kind>_<i>`.
std::string actor_body_name(const ActorSpec& spec, std::size_t i);

/// The scripted path of every actor over a track (and its road, for the height).
class ActorPaths {
 public:
  ActorPaths() = default;
  /// `road` may be null (the ideal plane z = 0); it must outlive this object.
  ActorPaths(std::vector<ActorSpec> specs, const Track& track, const Road* road);

  std::size_t size() const { return specs_.size(); }
  const std::vector<ActorSpec>& specs() const { return specs_; }
  /// World pose of actor i's frame at time t.
  Eigen::Isometry3d pose(std::size_t i, double t) const;
  /// Every actor's pose at time t, in order.
  std::vector<Eigen::Isometry3d> poses(double t) const;

 private:
  std::vector<ActorSpec> specs_;
  Polyline centreline_;
  const Road* road_ = nullptr;
};

/// The mocap index of each actor's body in a model built with them (build_world_mjcf); throws
/// MujocoError naming a body that is missing.
std::vector<int> actor_mocap_ids(const mjModel* model, const ActorPaths& paths);
/// Puts each actor's mocap body (mocap[i], from actor_mocap_ids) where its path is at time t.
void pose_actor_bodies(mjData* data, const std::vector<int>& mocap, const ActorPaths& paths,
                       double t);

}  // namespace limo::sim::world
