// The static MuJoCo world as an Embree 3 scene: ray casting and closest-surface queries.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

struct mjModel_;
typedef struct mjModel_ mjModel;

namespace limo::sim::sensors {

/// What a surface is, for the intensity model (cones are recognised by their geom names,
/// e.g. `cone_blue_12`, `cone_yellow_3`, `cone_orange_1`, `cone_big_orange_3`).
enum class SurfaceKind : std::uint8_t {
  kGround,
  kConeBlue,
  kConeYellow,
  kConeOrange,
  kConeBigOrange,
  kOther
};

/// One geometry of the Embree scene, tied back to the MuJoCo geom it came from.
struct SurfaceInfo {
  int mj_geom = -1;  ///< MuJoCo geom id
  std::string name;  ///< MuJoCo geom name ("" if unnamed)
  SurfaceKind kind = SurfaceKind::kOther;
  float reflectivity = 0.5f;  ///< -, diffuse reflectivity used for intensity (0..1)
  float z_min = 0.f;          ///< m, lowest world z of the geometry (cone base)
  float z_max = 0.f;          ///< m, highest world z of the geometry (cone tip)

  /// Reflectivity at world height z: cones carry horizontal stripes (as height fractions of the
  /// cone): blue and small orange a retro-reflective white band at 40-65 %, yellow a black band
  /// there, big orange two white bands at 30-45 % and 60-75 %. Other surfaces: `reflectivity`.
  float reflectivity_at(double z) const;
};

struct EmbreeSceneConfig {
  double plane_half_size =
      500.0;  ///< m, half-size of the quad that stands in for an infinite plane
  bool include_visual_only = false;        ///< true: also add geoms with contype = conaffinity = 0
  std::vector<int> excluded_groups = {2};  ///< MuJoCo geom groups left out (2 = the car)
};

/// A ray hit.
struct RayHit {
  bool hit = false;
  double range = 0.0;                                ///< m, along the unit direction
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit geometric normal, world frame
  unsigned geom = 0;                                 ///< index into EmbreeScene::surfaces()
};

/// Builds an Embree scene from the geoms of the MuJoCo world body (body 0): planes (finite quad),
/// boxes, meshes (triangles), height fields (their triangles, MuJoCo's diagonal split, as user
/// primitives of 16 x 16 cells) and cylinders, spheres, capsules (exact, Embree user geometry).
/// Geoms of bodies welded to the world (no joint on the way) count as static too; mocap bodies
/// (moved by script) never do (see MovingBodies). Ellipsoids
/// are rejected with std::invalid_argument naming the geom. Planes, height fields and geoms
/// named `ground` / `ground_*` are SurfaceKind::kGround.
/// Owns the Embree device and scene. Thread-safe for queries once built.
class EmbreeScene {
 public:
  explicit EmbreeScene(const mjModel* model, const EmbreeSceneConfig& config = {});
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  /// Closest hit along origin + s * direction (direction need not be unit), s in [0, max_range].
  RayHit intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                   double max_range = 1e30) const;

  /// m, Euclidean distance from p to the closest point of any surface (rtcPointQuery).
  /// Returns +infinity for an empty scene.
  double distance_to_surface(const Eigen::Vector3d& p) const;

  const std::vector<SurfaceInfo>& surfaces() const;
  std::size_t triangle_count() const;
  /// The RTCScene handle (for packet queries by SpinningLidar).
  void* rtc_scene() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace limo::sim::sensors
