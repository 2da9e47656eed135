#include "limo/sim/render/overlay_painter.hpp"

#include <GL/gl.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace limo::sim::render {

// The legacy GL 1.x / 1.5 entry points the painter uses, fetched by name.
struct OverlayPainter::Gl {
  void(GLAPIENTRY* PushAttrib)(GLbitfield);
  void(GLAPIENTRY* PopAttrib)();
  void(GLAPIENTRY* PushClientAttrib)(GLbitfield);
  void(GLAPIENTRY* PopClientAttrib)();
  void(GLAPIENTRY* MatrixMode)(GLenum);
  void(GLAPIENTRY* PushMatrix)();
  void(GLAPIENTRY* PopMatrix)();
  void(GLAPIENTRY* LoadMatrixd)(const GLdouble*);
  void(GLAPIENTRY* Viewport)(GLint, GLint, GLsizei, GLsizei);
  void(GLAPIENTRY* Enable)(GLenum);
  void(GLAPIENTRY* Disable)(GLenum);
  void(GLAPIENTRY* BlendFunc)(GLenum, GLenum);
  void(GLAPIENTRY* DepthFunc)(GLenum);
  void(GLAPIENTRY* DepthRange)(GLdouble, GLdouble);
  void(GLAPIENTRY* PointSize)(GLfloat);
  void(GLAPIENTRY* LineWidth)(GLfloat);
  void(GLAPIENTRY* Color4f)(GLfloat, GLfloat, GLfloat, GLfloat);
  void(GLAPIENTRY* EnableClientState)(GLenum);
  void(GLAPIENTRY* DisableClientState)(GLenum);
  void(GLAPIENTRY* VertexPointer)(GLint, GLenum, GLsizei, const void*);
  void(GLAPIENTRY* ColorPointer)(GLint, GLenum, GLsizei, const void*);
  void(GLAPIENTRY* DrawArrays)(GLenum, GLint, GLsizei);
  void(GLAPIENTRY* BindBuffer)(GLenum, GLuint);  // GL 1.5: unbind any VBO MuJoCo left bound
  void(GLAPIENTRY* UseProgram)(GLuint);          // GL 2.0: optional, fixed function only
};

namespace {

template <typename F>
void load_into(F& fn, const GlProcLoader& load, const char* name, bool required = true) {
  fn = reinterpret_cast<F>(load(name));
  if (fn == nullptr && required) {
    throw std::runtime_error(std::string("OverlayPainter: GL function ") + name +
                             " not available (is a GL context current?)");
  }
}

}  // namespace

OverlayPainter::OverlayPainter(const GlProcLoader& load) : gl_(std::make_unique<Gl>()) {
  Gl& g = *gl_;
  load_into(g.PushAttrib, load, "glPushAttrib");
  load_into(g.PopAttrib, load, "glPopAttrib");
  load_into(g.PushClientAttrib, load, "glPushClientAttrib");
  load_into(g.PopClientAttrib, load, "glPopClientAttrib");
  load_into(g.MatrixMode, load, "glMatrixMode");
  load_into(g.PushMatrix, load, "glPushMatrix");
  load_into(g.PopMatrix, load, "glPopMatrix");
  load_into(g.LoadMatrixd, load, "glLoadMatrixd");
  load_into(g.Viewport, load, "glViewport");
  load_into(g.Enable, load, "glEnable");
  load_into(g.Disable, load, "glDisable");
  load_into(g.BlendFunc, load, "glBlendFunc");
  load_into(g.DepthFunc, load, "glDepthFunc");
  load_into(g.DepthRange, load, "glDepthRange");
  load_into(g.PointSize, load, "glPointSize");
  load_into(g.LineWidth, load, "glLineWidth");
  load_into(g.Color4f, load, "glColor4f");
  load_into(g.EnableClientState, load, "glEnableClientState");
  load_into(g.DisableClientState, load, "glDisableClientState");
  load_into(g.VertexPointer, load, "glVertexPointer");
  load_into(g.ColorPointer, load, "glColorPointer");
  load_into(g.DrawArrays, load, "glDrawArrays");
  load_into(g.BindBuffer, load, "glBindBuffer");
  load_into(g.UseProgram, load, "glUseProgram", /*required=*/false);
}

OverlayPainter::~OverlayPainter() = default;

void OverlayPainter::draw(const GlCamera& camera, int width, int height,
                          const Overlays& overlays) const {
  if (overlays.empty() || width <= 0 || height <= 0) {
    return;
  }
  for (const PointCloud& cloud : overlays.clouds) {  // validate before touching GL state
    if (!cloud.colors.empty() && cloud.colors.size() != cloud.points.size()) {
      throw std::invalid_argument("OverlayPainter: point cloud has " +
                                  std::to_string(cloud.points.size()) + " points but " +
                                  std::to_string(cloud.colors.size()) + " colours");
    }
  }
  const Gl& g = *gl_;
  g.PushAttrib(GL_ALL_ATTRIB_BITS);
  g.PushClientAttrib(GL_CLIENT_ALL_ATTRIB_BITS);
  if (g.UseProgram != nullptr) {
    g.UseProgram(0);
  }
  g.BindBuffer(GL_ARRAY_BUFFER, 0);

  // The same matrices MuJoCo's mjr_render used for the scene (see OffscreenRenderer).
  const Eigen::Matrix4d projection = camera.projection_matrix(double(width) / double(height));
  const Eigen::Matrix4d view = camera.view_matrix();
  g.MatrixMode(GL_PROJECTION);
  g.PushMatrix();
  g.LoadMatrixd(projection.data());  // Eigen is column-major, as GL expects
  g.MatrixMode(GL_MODELVIEW);
  g.PushMatrix();
  g.LoadMatrixd(view.data());
  g.Viewport(0, 0, width, height);

  g.Disable(GL_LIGHTING);
  g.Disable(GL_TEXTURE_2D);
  g.Disable(GL_CULL_FACE);
  g.Disable(GL_FOG);
  g.Enable(GL_BLEND);
  g.BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  g.DepthFunc(GL_LEQUAL);
  g.EnableClientState(GL_VERTEX_ARRAY);

  for (const PointCloud& cloud : overlays.clouds) {
    if (cloud.points.empty()) {
      continue;
    }
    cloud.depth_test ? g.Enable(GL_DEPTH_TEST) : g.Disable(GL_DEPTH_TEST);
    g.DepthRange(0.0, 1.0 - std::clamp(double(cloud.depth_bias), 0.0, 0.5));
    g.PointSize(cloud.size_px);
    g.VertexPointer(3, GL_FLOAT, sizeof(Eigen::Vector3f), cloud.points.data());
    if (cloud.colors.empty()) {
      g.Color4f(cloud.uniform_color.r / 255.0F, cloud.uniform_color.g / 255.0F,
                cloud.uniform_color.b / 255.0F, 1.0F);
    } else {
      g.EnableClientState(GL_COLOR_ARRAY);
      g.ColorPointer(3, GL_UNSIGNED_BYTE, sizeof(Rgb8), cloud.colors.data());
    }
    g.DrawArrays(GL_POINTS, 0, GLsizei(cloud.points.size()));
    g.DisableClientState(GL_COLOR_ARRAY);
  }
  g.DepthRange(0.0, 1.0);

  for (const Polyline& line : overlays.polylines) {
    if (line.points.size() < 2) {
      continue;
    }
    line.depth_test ? g.Enable(GL_DEPTH_TEST) : g.Disable(GL_DEPTH_TEST);
    g.LineWidth(line.width_px);
    g.Color4f(line.color.r, line.color.g, line.color.b, line.color.a);
    g.VertexPointer(3, GL_FLOAT, sizeof(Eigen::Vector3f), line.points.data());
    g.DrawArrays(GL_LINE_STRIP, 0, GLsizei(line.points.size()));
  }

  g.Disable(GL_DEPTH_TEST);
  for (const Marker& marker : overlays.markers) {
    g.PointSize(marker.size_px);
    g.Color4f(marker.color.r, marker.color.g, marker.color.b, marker.color.a);
    g.VertexPointer(3, GL_FLOAT, sizeof(Eigen::Vector3f), marker.position.data());
    g.DrawArrays(GL_POINTS, 0, 1);
  }

  g.MatrixMode(GL_MODELVIEW);
  g.PopMatrix();
  g.MatrixMode(GL_PROJECTION);
  g.PopMatrix();
  g.PopClientAttrib();
  g.PopAttrib();
}

}  // namespace limo::sim::render
