#pragma once
// Test helpers: inline MJCF loading and MuJoCo warnings/errors turned into test failures.

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

namespace limo::sim::render::test {

inline void on_mujoco_warning(const char* msg) {
  ADD_FAILURE() << "MuJoCo warning: " << msg;
}
inline void on_mujoco_error(const char* msg) {
  std::fprintf(stderr, "MuJoCo error: %s\n", msg);
  std::abort();  // never throw through MuJoCo's C frames
}

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

inline ModelPtr load_xml(const std::string& xml) {
  mju_user_warning = on_mujoco_warning;
  mju_user_error = on_mujoco_error;
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), "scene.xml", int(xml.size() + 1)) != 0) {
    throw std::runtime_error("cannot make VFS file");
  }
  char* buffer = static_cast<char*>(vfs->filedata[mj_findFileVFS(vfs.get(), "scene.xml")]);
  std::copy(xml.begin(), xml.end(), buffer);
  buffer[xml.size()] = '\0';
  char error[1000] = "";
  mjModel* m = mj_loadXML("scene.xml", vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (m == nullptr) {
    throw std::runtime_error(std::string("MJCF: ") + error);
  }
  return ModelPtr(m);
}

}  // namespace limo::sim::render::test
