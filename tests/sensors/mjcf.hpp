// Test helper: an mjModel from an inline MJCF string, with MuJoCo errors and warnings as failures.
#pragma once

#include <mujoco/mujoco.h>

#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

namespace limo::sim::sensors::test {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;

inline void throw_mujoco_error(const char* msg) {
  throw std::runtime_error(std::string("MuJoCo error: ") + msg);
}
// Warnings are recorded (not thrown through MuJoCo's C frames) and turned into a failure below.
inline std::string& last_mujoco_warning() {
  static std::string w;
  return w;
}
inline void record_mujoco_warning(const char* msg) { last_mujoco_warning() = msg; }

/// Compiles `xml` through MuJoCo's virtual file system; throws with MuJoCo's message on error.
inline ModelPtr load_mjcf(const std::string& xml) {
  mju_user_error = throw_mujoco_error;
  mju_user_warning = record_mujoco_warning;
  last_mujoco_warning().clear();
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, int(xml.size())) != 0)
    throw std::runtime_error("VFS full");
  const int i = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[i], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error(std::string("MJCF load failed: ") + error);
  if (!last_mujoco_warning().empty()) {
    mj_deleteModel(m);
    throw std::runtime_error("MuJoCo warning while loading: " + last_mujoco_warning());
  }
  return ModelPtr(m);
}

}  // namespace limo::sim::sensors::test
