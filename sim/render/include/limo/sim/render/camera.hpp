#pragma once
// Camera specifications (top / chase / free) and the pinhole camera they resolve to.
// The same GlCamera drives MuJoCo's mjr_render and our own overlay drawing, so overlays
// line up with the scene exactly.

#include <Eigen/Core>
#include <variant>

namespace limo::sim::render {

/// Straight-down view fitted to an axis-aligned box: world +x is image right, +y image up.
/// A high perspective camera with a narrow field of view (MuJoCo 2.2.2 has no orthographic mode).
struct TopCamera {
  Eigen::Vector3d box_min{-10.0, -10.0, 0.0};  ///< box to fit, world frame [m]
  Eigen::Vector3d box_max{10.0, 10.0, 1.0};    ///< box to fit, world frame [m]
  double margin = 0.05;                        ///< extra border, fraction of the box size [-]
  double fovy = 0.35;                          ///< vertical field of view [rad]
};

/// Behind and above a pose, looking ahead along its heading.
struct ChaseCamera {
  Eigen::Vector3d target{0.0, 0.0, 0.0};  ///< followed position, world frame [m]
  double yaw = 0.0;                       ///< heading of the followed body [rad]
  double back = 6.0;                      ///< distance behind the target [m]
  double height = 2.5;                    ///< height above the target [m]
  double look_ahead = 3.0;                ///< looked-at point ahead of the target [m]
  double fovy = 0.9;                      ///< vertical field of view [rad]
};

/// Orbit camera around a look-at point (MuJoCo's free camera convention, in radians).
struct FreeCamera {
  Eigen::Vector3d lookat{0.0, 0.0, 0.0};  ///< orbit centre, world frame [m]
  double distance = 10.0;                 ///< camera to lookat [m]
  double azimuth = 0.0;                   ///< about world z; 0 looks along +x [rad]
  double elevation = -0.5;                ///< negative looks down [rad]
  double fovy = 0.8;                      ///< vertical field of view [rad]
};

using CameraSpec = std::variant<TopCamera, ChaseCamera, FreeCamera>;

/// A resolved pinhole camera (OpenGL conventions: looks along `forward`, `up` is image up).
struct GlCamera {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< world frame [m]
  Eigen::Vector3d forward = Eigen::Vector3d::UnitX();  ///< unit viewing direction
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();       ///< unit, orthogonal to forward
  double fovy = 0.8;                                   ///< vertical field of view [rad]
  double near = 0.05;                                  ///< near clip distance [m]
  double far = 500.0;                                  ///< far clip distance [m]

  /// Column-major 4x4 OpenGL matrices for a viewport of aspect width/height.
  Eigen::Matrix4d view_matrix() const;
  Eigen::Matrix4d projection_matrix(double aspect) const;
};

/// Resolves a camera spec for an image of the given aspect ratio (width / height).
GlCamera resolve_camera(const CameraSpec& spec, double aspect);

/// Pixel coordinates (x right, y down, pixel centres at +0.5) of a world point, or
/// nothing if it is behind the camera.
struct Projection {
  bool visible = false;  ///< in front of the camera and inside the image
  double x = 0.0;        ///< column [px]
  double y = 0.0;        ///< row from the top [px]
};
Projection project(const GlCamera& camera, int width, int height, const Eigen::Vector3d& p_world);

}  // namespace limo::sim::render
