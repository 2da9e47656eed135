#include "limo/sim/render/offscreen_renderer.hpp"

#include <GL/osmesa.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "limo/sim/render/overlay_painter.hpp"

namespace limo::sim::render {

struct OffscreenRenderer::Context {
  OSMesaContext osmesa = nullptr;
  std::vector<unsigned char> window_buffer;  // OSMesa's own framebuffer (unused for drawing)
  mjvScene scene{};
  mjvOption option{};
  mjrContext gpu{};
  std::unique_ptr<OverlayPainter> painter;
  const mjModel* model = nullptr;

  void make_current(int width, int height) {
    if (!OSMesaMakeCurrent(osmesa, window_buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
      throw std::runtime_error("OffscreenRenderer: OSMesaMakeCurrent failed");
    }
  }
  // Releases the context so another (e.g. a GLFW window's) can be made current.
  static void release() { OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0); }

  ~Context() {
    if (osmesa != nullptr) {
      OSMesaMakeCurrent(osmesa, window_buffer.data(), GL_UNSIGNED_BYTE, 1, 1);
      painter.reset();
      mjr_freeContext(&gpu);
      release();
      OSMesaDestroyContext(osmesa);
    }
    mjv_freeScene(&scene);
  }
};

namespace {
void* osmesa_proc(const char* name) {
  return reinterpret_cast<void*>(OSMesaGetProcAddress(name));
}
}  // namespace

OffscreenRenderer::OffscreenRenderer(const mjModel* model, int width, int height,
                                     RenderOptions options)
    : ctx_(std::make_unique<Context>()), width_(width), height_(height) {
  if (model == nullptr) {
    throw std::invalid_argument("OffscreenRenderer: model is null");
  }
  if (width <= 0 || height <= 0 || width > 8192 || height > 8192) {
    throw std::invalid_argument("OffscreenRenderer: image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " out of range (1..8192)");
  }
  Context& c = *ctx_;
  c.model = model;
  c.osmesa = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (c.osmesa == nullptr) {
    throw std::runtime_error("OffscreenRenderer: OSMesaCreateContextExt failed");
  }
  c.window_buffer.resize(std::size_t(width) * std::size_t(height) * 4);
  c.make_current(width, height);

  // MuJoCo sizes its off-screen framebuffer from the model's <visual><global offwidth ...>.
  // A shallow copy of the model struct with our size avoids asking users to edit their MJCF;
  // mjr_makeContext only reads it.
  mjModel sized = *model;
  sized.vis.global.offwidth = width;
  sized.vis.global.offheight = height;
  sized.vis.quality.offsamples = std::max(0, options.samples);
  sized.vis.quality.shadowsize = options.shadows ? model->vis.quality.shadowsize : 0;

  mjv_defaultScene(&c.scene);
  mjv_makeScene(model, &c.scene, model->ngeom + std::max(0, options.extra_geoms));
  set_visible_groups(c.option, options.show_group);
  mjr_defaultContext(&c.gpu);
  mjr_makeContext(&sized, &c.gpu, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &c.gpu);
  if (c.gpu.currentBuffer != mjFB_OFFSCREEN) {
    Context::release();
    throw std::runtime_error("OffscreenRenderer: MuJoCo's off-screen framebuffer is unavailable");
  }
  c.scene.flags[mjRND_SHADOW] = options.shadows ? 1 : 0;
  c.painter = std::make_unique<OverlayPainter>(osmesa_proc);
  Context::release();
}

OffscreenRenderer::~OffscreenRenderer() = default;

Image OffscreenRenderer::render(const mjData* data, const CameraSpec& camera,
                                const Overlays& overlays) {
  if (data == nullptr) {
    throw std::invalid_argument("OffscreenRenderer::render: data is null");
  }
  Context& c = *ctx_;
  c.make_current(width_, height_);
  mjr_setBuffer(mjFB_OFFSCREEN, &c.gpu);
  last_camera_ = resolve_camera(camera, double(width_) / double(height_));

  // 1. MuJoCo's scene, seen by our camera. mjv_updateScene only reads data (its signature
  //    predates const-correctness), so the const_cast is safe.
  mjvCamera unused_camera;
  mjv_defaultCamera(&unused_camera);
  mjv_updateScene(c.model, const_cast<mjData*>(data), &c.option, nullptr, &unused_camera, mjCAT_ALL,
                  &c.scene);
  apply_camera(last_camera_, c.scene);
  const mjrRect viewport{0, 0, width_, height_};
  mjr_render(viewport, &c.scene, &c.gpu);

  // 2. Our overlays, with the same matrices.
  c.painter->draw(last_camera_, width_, height_, overlays);

  // 3. Read back (GL rows are bottom-up) and flip to top-down.
  std::vector<unsigned char> bottom_up(std::size_t(width_) * std::size_t(height_) * 3);
  mjr_readPixels(bottom_up.data(), nullptr, viewport, &c.gpu);
  Context::release();

  Image image(width_, height_);
  const std::size_t row = std::size_t(width_) * 3;
  for (int y = 0; y < height_; ++y) {
    std::copy_n(bottom_up.data() + std::size_t(height_ - 1 - y) * row, row,
                image.rgb.data() + std::size_t(y) * row);
  }
  return image;
}

}  // namespace limo::sim::render
