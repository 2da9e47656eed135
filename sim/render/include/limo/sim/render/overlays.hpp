#pragma once
// Things drawn over the MuJoCo scene with our own OpenGL calls: trajectories, point clouds,
// markers. Plain data, filled by the harness, drawn by OffscreenRenderer and Viewer alike.

#include <Eigen/Core>
#include <vector>

#include "limo/sim/render/image.hpp"

namespace limo::sim::render {

/// RGBA colour with float components in [0, 1].
struct Rgba {
  float r = 1.0F;  ///< red [0, 1]
  float g = 1.0F;  ///< green [0, 1]
  float b = 1.0F;  ///< blue [0, 1]
  float a = 1.0F;  ///< opacity [0, 1]
};

/// A trajectory or any connected line strip.
struct Polyline {
  std::vector<Eigen::Vector3f> points;  ///< world frame [m]
  Rgba color{1.0F, 0.0F, 0.0F, 1.0F};   ///< line colour
  float width_px = 3.0F;                ///< line width [px]
  bool depth_test = false;              ///< false: always drawn on top of the scene
};

/// A point cloud, one colour per point (or one for all when `colors` is empty).
struct PointCloud {
  std::vector<Eigen::Vector3f> points;  ///< world frame [m]
  std::vector<Rgb8> colors;             ///< empty, or one per point
  Rgb8 uniform_color{255, 255, 255};    ///< used when `colors` is empty
  float size_px = 2.0F;                 ///< point size [px]
  bool depth_test = true;               ///< true: hidden behind nearer scene surfaces
  /// With depth_test, points win against the surface they lie on: window depth is pulled
  /// toward the camera by up to this much (glDepthRange(0, 1 - bias)) [-, of the 0..1 range]
  float depth_bias = 2e-4F;
};

/// A single highlighted position (drawn as a square dot).
struct Marker {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  ///< world frame [m]
  Rgba color{1.0F, 1.0F, 0.0F, 1.0F};                  ///< colour
  float size_px = 10.0F;                               ///< side length [px]
};

struct Overlays {
  std::vector<PointCloud> clouds;   ///< drawn first
  std::vector<Polyline> polylines;  ///< drawn over the clouds
  std::vector<Marker> markers;      ///< drawn last
  bool empty() const { return clouds.empty() && polylines.empty() && markers.empty(); }
};

}  // namespace limo::sim::render
