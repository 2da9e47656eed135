// MJCF generation for a world: ground, friction patches, static cone meshes,
// optional surroundings, and the car.
//
// Geometry contract (the sensors' Embree scene is built from the compiled mjModel):
//  - All static scene geometry is geoms of the world body (body 0), of type plane, box,
//    cylinder or mesh. Scene geoms are in geom group 0 (ground, surroundings) or group 1
//    (cones, decals). The car's geoms are all in geom group 2 (bodies != 0).
//  - Cones are mesh geoms named `cone_<type>_<index>` (type: blue, yellow, orange,
//    big_orange; index: position in Track::cones), meshes `cone_small` and `cone_big`:
//    a truncated cone on a square base plate, base centred at the cone position on z = 0.
//    Cones do not collide: they are visual / LiDAR targets.
//  - Collisions are explicit <contact><pair>s only (all geoms have contype = conaffinity = 0):
//    wheel spheres x ground (condim 1), chassis shell x ground and x every obstacle (condim 3).
//  - Friction patches are data (FrictionPatch); optional visual decals are thin boxes in
//    group 1 named `patch_<index>`, with contype = conaffinity = 0.
//  - Moving actors (SceneOptions.actors): mocap bodies `actor_<kind>_<i>` children of the world
//    body, their geoms in group 3, contype = conaffinity = 0 (World moves them; no contact).
//  - Surroundings: boxes named `barrier_*`, `tyrewall_*` (cylinders), `building_*`, group 0.
//  - A modelled road (SceneOptions.road) with roughness or kerbs replaces the ground plane by a
//    height field geom `ground` (asset `road`, group 0) over the road grid, framed by four
//    boxes `ground_frame_<k>` whose tops are the plane z = 0 out to ground_half_size. Its heights
//    are not in the MJCF text: write them into the compiled model with write_road_heights
//    (World does). Cones stand on the road; friction-patch decals are left out on a rough road
//    (flat boxes would cut through it). The wheels then have no MuJoCo contact pairs: the tyre
//    model (world.cpp) finds their contact on the Road itself.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "limo/sim/world/actors.hpp"
#include "limo/sim/world/car_params.hpp"
#include "limo/sim/world/mujoco_util.hpp"
#include "limo/sim/world/road.hpp"
#include "limo/sim/world/track.hpp"

namespace limo::sim::world {

/// A region of the ground with its own friction coefficient (a simple polygon, any winding).
struct FrictionPatch {
  std::vector<Eigen::Vector2d> polygon;  ///< m, world xy vertices (>= 3)
  double mu = 0.1;                       ///< -, friction coefficient inside

  /// Axis-aligned rectangle helper.
  static FrictionPatch rectangle(const Eigen::Vector2d& min_xy, const Eigen::Vector2d& max_xy,
                                 double mu);
  bool contains(const Eigen::Vector2d& p) const;
};

/// Friction of the ground: the last patch containing a point wins, else the default.
struct GroundFriction {
  double mu_default = 1.3;             ///< -, dry asphalt with FS slicks
  std::vector<FrictionPatch> patches;  ///< low (or high) grip zones

  double mu_at(const Eigen::Vector2d& p) const;
};

struct SurroundingsOptions {
  bool enabled = false;    ///< master switch for everything below
  bool barriers = true;    ///< concrete barrier segments around the track's bounding box
  bool tyre_walls = true;  ///< stacks of tyres (cylinders) at the corners of the box
  bool buildings = true;   ///< a few boxes / buildings further out
  double margin = 12.0;    ///< m, barrier distance outside the cones' bounding box
  unsigned seed = 7;       ///< RNG seed for building placement
};

struct SceneOptions {
  GroundFriction ground;             ///< friction patches (data; the physics uses it)
  bool patch_decals = true;          ///< draw friction patches as thin visual boxes
  SurroundingsOptions surroundings;  ///< optional static objects
  double timestep = 0.001;           ///< s, physics step
  double ground_half_size = 400.0;   ///< m, half extent of the ground plane
  RoadOptions road;                  ///< road model (default none: the ideal plane)
  std::vector<ActorSpec> actors;     ///< moving actors (mocap bodies, group 3; actors.hpp)
};

/// Names of the car's elements in the generated MJCF (stable, for lookups).
struct CarNames {
  static constexpr const char* kChassis = "chassis";
  static constexpr const char* kImuSite = "imu";
  static constexpr const char* kImuMount = "imu_mount";  ///< the isolated IMU's body
  static constexpr const char* kRoadHfield = "road";     ///< height-field asset of the road
  static constexpr const char* kLidarSite = "lidar";
  static constexpr const char* kAccelerometer = "imu_acc";
  /// Wheel index order everywhere: 0 front-left, 1 front-right, 2 rear-left, 3 rear-right.
  static constexpr const char* kWheel[4] = {"wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr"};
};

/// Geom group numbers (see the contract above).
inline constexpr int kGroupGround = 0;
inline constexpr int kGroupCones = 1;
inline constexpr int kGroupCar = 2;
inline constexpr int kGroupActors = 3;  ///< moving actors' mocap bodies (actors.hpp)

/// Side of a cone's square base plate (its footprint, axis-aligned in the world), m: the
/// official 228 mm (small) or 285 mm (big orange).
double cone_base_size(ConeType type);

/// An axis-aligned rectangle of the chassis frame (x forward, y left, origin on the ground
/// below the rear axle centre), m.
struct FootprintBox {
  Eigen::Vector2d min = Eigen::Vector2d::Zero();
  Eigen::Vector2d max = Eigen::Vector2d::Zero();
};

/// The car seen from above, as build_world_mjcf builds it: the parts low enough to touch a cone
/// (the chassis shell, the front wing, the four tyres, the front ones unsteered); the rear
/// wing, 1 m up, passes over the cones. For counting cone hits from ground truth (cones do
/// not collide in the physics).
std::vector<FootprintBox> car_footprint(const CarParams& car);

/// Vertices (x, y, z) and triangles of the cone mesh (small or big), base on z = 0.
void cone_mesh(bool big, std::vector<Eigen::Vector3f>& vertices,
               std::vector<Eigen::Vector3i>& faces);

/// Complete MJCF text for track + car + options. The car's free joint starts at the
/// track's start pose (front wing at Track::start), on the road when one is given. A modelled
/// road (options.road.modelled()) needs its generated Road (throws std::invalid_argument
/// without it).
std::string build_world_mjcf(const Track& track, const CarParams& car, const SceneOptions& options,
                             const Road* road = nullptr);

/// Copies the road grid's heights into the compiled model's height field `road` (a model built
/// from build_world_mjcf with that road). Throws MujocoError when the model's height field does
/// not match the grid.
void write_road_heights(mjModel* model, const Road& road);

}  // namespace limo::sim::world
