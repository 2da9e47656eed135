#pragma once
// Off-screen rendering of a MuJoCo scene with overlays, through OSMesa (software GL, no
// display needed). One renderer owns one OSMesa context; it makes it current for each
// render() and releases it afterwards, so a GLFW window may live in the same process.

#include <mujoco/mujoco.h>

#include <memory>

#include "limo/sim/render/camera.hpp"
#include "limo/sim/render/image.hpp"
#include "limo/sim/render/overlays.hpp"
#include "limo/sim/render/scene_camera.hpp"

namespace limo::sim::render {

struct RenderOptions {
  int extra_geoms = 2000;  ///< room in the mjvScene beyond the model's own geoms [-]
  int samples = 4;         ///< multisampling of the off-screen buffer [-]
  bool shadows = false;    ///< shadows double the frame time (~65 -> ~130 ms at 1280x720)
  bool show_group[6] = {true, true, true, true, false, false};  ///< visible geom groups (3: actors)
};

class OffscreenRenderer {
 public:
  /// Creates the OSMesa context and MuJoCo's GL resources (~100 ms). `model` must outlive
  /// the renderer. Throws std::runtime_error if OSMesa or MuJoCo cannot set up.
  OffscreenRenderer(const mjModel* model, int width, int height, RenderOptions options = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  /// Renders the scene in `data` seen by `camera`, then the overlays on top.
  Image render(const mjData* data, const CameraSpec& camera, const Overlays& overlays = {});

  /// The camera used for the last render() (to project points the same way).
  const GlCamera& last_camera() const { return last_camera_; }

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  struct Context;  // OSMesa context + MuJoCo scene/context, hidden from includers
  std::unique_ptr<Context> ctx_;
  int width_;
  int height_;
  GlCamera last_camera_;
};

}  // namespace limo::sim::render
