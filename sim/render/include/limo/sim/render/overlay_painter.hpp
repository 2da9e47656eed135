#pragma once
// Draws Overlays with legacy OpenGL (vertex arrays) into whatever context is current.
//
// GL entry points are fetched through a loader (OSMesaGetProcAddress or glfwGetProcAddress)
// instead of being linked, so this code binds to the right GL implementation in both the
// OSMesa renderer and the GLFW viewer, and neither target links libGL/libOpenGL directly.

#include <functional>
#include <memory>

#include "limo/sim/render/camera.hpp"
#include "limo/sim/render/overlays.hpp"

namespace limo::sim::render {

/// Returns the address of a GL function by name (nullptr if unknown).
using GlProcLoader = std::function<void*(const char* name)>;

class OverlayPainter {
 public:
  /// Loads the GL functions it needs; a GL context must be current. Throws on a missing one.
  explicit OverlayPainter(const GlProcLoader& load);
  ~OverlayPainter();
  OverlayPainter(const OverlayPainter&) = delete;
  OverlayPainter& operator=(const OverlayPainter&) = delete;

  /// Draws `overlays` into the bound framebuffer's viewport (0, 0, width, height), seen by
  /// `camera`; leaves the GL state as it found it.
  void draw(const GlCamera& camera, int width, int height, const Overlays& overlays) const;

 private:
  struct Gl;
  std::unique_ptr<Gl> gl_;
};

}  // namespace limo::sim::render
