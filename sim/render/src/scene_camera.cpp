#include "limo/sim/render/scene_camera.hpp"

#include <cmath>

namespace limo::sim::render {

void apply_camera(const GlCamera& camera, mjvScene& scene) {
  // mjr_render builds glFrustum(center -/+ aspect * (top - bottom) / 2, bottom, top, near, far)
  // and a look-at from pos/forward/up: symmetric bounds reproduce projection_matrix().
  const float top = float(camera.near * std::tan(0.5 * camera.fovy));
  for (mjvGLCamera& eye : scene.camera) {
    for (int i = 0; i < 3; ++i) {
      eye.pos[i] = float(camera.position[i]);
      eye.forward[i] = float(camera.forward[i]);
      eye.up[i] = float(camera.up[i]);
    }
    eye.frustum_center = 0.0F;
    eye.frustum_bottom = -top;
    eye.frustum_top = top;
    eye.frustum_near = float(camera.near);
    eye.frustum_far = float(camera.far);
  }
  scene.enabletransform = 0;
  scene.stereo = mjSTEREO_NONE;
}

void set_visible_groups(mjvOption& option, const bool (&groups)[6]) {
  mjv_defaultOption(&option);
  for (int i = 0; i < 6; ++i) {
    option.geomgroup[i] = groups[i] ? 1 : 0;
  }
}

}  // namespace limo::sim::render
