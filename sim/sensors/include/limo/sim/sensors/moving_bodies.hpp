// The world's moving bodies (MuJoCo mocap bodies: another car, marshals) for the LiDAR: exact
// ray intersection with their primitives at each ray's own firing time.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "limo/sim/sensors/embree_scene.hpp"
#include "limo/sim/sensors/pose_motion.hpp"

struct mjModel_;
typedef struct mjModel_ mjModel;

namespace limo::sim::sensors {

/// Every mocap body of a MuJoCo model with its geoms (box, cylinder, capsule, sphere; others are
/// rejected with std::invalid_argument naming the geom), posed by set_motion() for a time
/// interval and intersected analytically in each primitive's frame, at the pose interpolated to
/// the ray's time (a moving body's pose is exact per ray, which one Embree commit per call could
/// not give: a car at 20 m/s moves 2 cm within one 1 ms call).
///
/// Reflectivity comes from the geom name's last `_` part (world/actors.cpp names them): `paint`
/// 0.3, `black` (tyres, carbon wings) 0.05, `vest` (fluorescent fabric) 0.6, `skin` 0.5, else
/// 0.5. Assumed values inside the range of diffuse targets the LiDAR datasheets state their
/// detection range for (10 % and 80 % reflectivity at 905 nm); the tyre's is the dark target the
/// detection threshold acts on.
class MovingBodies {
 public:
  struct Hit {
    double range = 0.0;                                ///< m, along the unit direction
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit, world frame, facing the ray
    std::size_t surface = 0;                           ///< index into surfaces()
  };

  explicit MovingBodies(const mjModel* model);

  std::size_t bodies() const { return bodies_.size(); }
  /// One SurfaceInfo per geom (kind kOther, name = the geom's or else its body's).
  const std::vector<SurfaceInfo>& surfaces() const { return surfaces_; }

  /// The bodies' poses at both ends of (t_a, t_b] (one per body, in model order): rays in
  /// between see each body at the slerp / lerp of the two. Throws std::invalid_argument on a
  /// wrong count or t_b < t_a.
  void set_motion(std::span<const Eigen::Isometry3d> at_a, double t_a,
                  std::span<const Eigen::Isometry3d> at_b, double t_b);

  /// The nearest hit with range in (0, max_range] of the ray origin + s * direction (unit)
  /// fired at time t, or nothing.
  std::optional<Hit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                               double t, double max_range) const;

 private:
  struct Geom {
    int type;                  // mjtGeom
    Eigen::Vector3d size;      // MuJoCo's geom size
    Eigen::Isometry3d T_body;  // geom in the body frame
    std::size_t surface;
  };
  struct Body {
    int mj_body;
    std::vector<Geom> geoms;
    double radius = 0.0;  // m, bounding sphere about the body origin
    PoseMotion motion{0.0, 0.0, Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()};
  };
  std::vector<Body> bodies_;
  std::vector<SurfaceInfo> surfaces_;
};

}  // namespace limo::sim::sensors
