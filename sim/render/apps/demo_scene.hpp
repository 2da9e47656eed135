#pragma once
// A small inline scene for the render/viewer examples: a grey ground, a few static shapes,
// a mesh, a "car" (mocap box driven on a circle), a free box that falls, and ray-cast
// LiDAR-like points from the car (mj_ray), so every overlay kind has real data.

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "limo/sim/render/colormap.hpp"
#include "limo/sim/render/overlays.hpp"

namespace limo::sim::render::demo {

inline constexpr char kSceneXml[] = R"(
<mujoco model="render_demo">
  <compiler autolimits="true" angle="radian"/>
  <option timestep="0.002"/>
  <visual><headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.05 0.05 0.05"/></visual>
  <asset>
    <mesh name="pyramid" vertex="0 0 0  1.5 0 0  0 1.5 0  0 0 1.5"/>
  </asset>
  <worldbody>
    <light pos="10 -10 30" dir="-0.3 0.3 -1" specular="0.1 0.1 0.1"/>
    <geom name="ground" type="plane" size="30 30 0.1" rgba="0.5 0.5 0.5 1"/>
    <geom name="red_box" type="box" pos="6 4 0.5" size="1 1 0.5" rgba="0.9 0.1 0.1 1"/>
    <geom name="blue_cyl" type="cylinder" pos="-5 3 0.6" size="0.8 0.6" rgba="0.1 0.2 0.9 1"/>
    <geom name="pyramid" type="mesh" mesh="pyramid" pos="-4 -6 0" rgba="0.9 0.8 0.1 1"/>
    <body name="car" mocap="true" pos="8 0 0.35">
      <geom type="box" size="0.6 0.3 0.2" rgba="0.1 0.7 0.2 1" group="2" contype="0" conaffinity="0"/>
    </body>
    <body name="dropper" pos="0 0 3">
      <freejoint/>
      <geom type="box" size="0.3 0.3 0.3" rgba="0.8 0.4 0.0 1"/>
    </body>
  </worldbody>
</mujoco>)";

// Loads the inline scene; MuJoCo's errors become exceptions with the compiler's message.
inline mjModel* load_xml_string(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();  // large struct: keep it off the stack
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), "scene.xml", int(xml.size() + 1)) != 0) {
    throw std::runtime_error("inline MJCF: cannot create the in-memory file");
  }
  char* buffer = static_cast<char*>(vfs->filedata[mj_findFileVFS(vfs.get(), "scene.xml")]);
  std::copy(xml.begin(), xml.end(), buffer);
  buffer[xml.size()] = '\0';
  char error[1000] = "";
  mjModel* m = mj_loadXML("scene.xml", vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (m == nullptr) {
    throw std::runtime_error(std::string("inline MJCF: ") + error);
  }
  return m;
}

inline mjModel* load_scene() {
  return load_xml_string(kSceneXml);
}

/// Drives the mocap car on a circle of radius 8 m at 4 m/s.
inline void drive_car(const mjModel* m, mjData* d) {
  const double w = 4.0 / 8.0;
  const double a = w * d->time;
  d->mocap_pos[0] = 8.0 * std::cos(a);
  d->mocap_pos[1] = 8.0 * std::sin(a);
  d->mocap_pos[2] = 0.35;
  const double yaw = a + M_PI / 2;
  d->mocap_quat[0] = std::cos(yaw / 2);
  d->mocap_quat[1] = 0;
  d->mocap_quat[2] = 0;
  d->mocap_quat[3] = std::sin(yaw / 2);
  (void)m;
}

/// A 2-D "LiDAR" scan from the car: `n` horizontal rays plus a few tilted rings, cast with
/// mj_ray (car geoms excluded through their group), coloured by range.
inline PointCloud scan_from_car(const mjModel* m, const mjData* d, int n = 720) {
  PointCloud cloud;
  cloud.size_px = 3.0F;
  const int car = mj_name2id(m, mjOBJ_BODY, "car");
  const mjtNum* p = d->xpos + 3 * car;
  const mjtNum origin[3] = {p[0], p[1], p[2] + 0.4};
  const mjtByte groups[6] = {1, 1, 0, 1, 1, 1};  // skip group 2: the car itself
  std::vector<float> ranges;
  for (const double tilt : {0.0, -0.08, -0.16}) {
    for (int i = 0; i < n; ++i) {
      const double az = 2.0 * M_PI * i / n;
      const mjtNum dir[3] = {std::cos(tilt) * std::cos(az), std::cos(tilt) * std::sin(az),
                             std::sin(tilt)};
      int geom = -1;
      const mjtNum r = mj_ray(m, d, origin, dir, groups, 1, -1, &geom);
      if (r > 0 && r < 40) {
        cloud.points.emplace_back(float(origin[0] + r * dir[0]), float(origin[1] + r * dir[1]),
                                  float(origin[2] + r * dir[2]));
        ranges.push_back(float(r));
      }
    }
  }
  cloud.colors = colorize(ranges, 0.0F, 20.0F, ColorMap::kTurbo);
  return cloud;
}

}  // namespace limo::sim::render::demo
