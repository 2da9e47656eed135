#pragma once
// Bridge between our GlCamera and MuJoCo's mjvScene (no GL calls, no GL library needed).

#include <mujoco/mujoco.h>

#include "limo/sim/render/camera.hpp"

namespace limo::sim::render {

/// Overwrites the scene's two eye cameras with `camera` (call after mjv_updateScene, before
/// mjr_render), so mjr_render uses exactly GlCamera::projection_matrix/view_matrix, the
/// matrices OverlayPainter draws with.
void apply_camera(const GlCamera& camera, mjvScene& scene);

/// Fills `option` with MuJoCo's defaults and the given geom group visibility.
void set_visible_groups(mjvOption& option, const bool (&groups)[6]);

}  // namespace limo::sim::render
