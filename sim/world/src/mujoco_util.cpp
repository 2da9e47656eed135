#include "limo/sim/world/mujoco_util.hpp"

#include <cstring>
#include <mutex>

namespace limo::sim::world {

namespace {

std::mutex& warningMutex() {
  static std::mutex m;
  return m;
}
std::vector<std::string>& warningList() {
  static std::vector<std::string> w;
  return w;
}

void onError(const char* msg) {
  throw MujocoError(std::string("MuJoCo error: ") + msg);
}

void onWarning(const char* msg) {
  std::lock_guard<std::mutex> lock(warningMutex());
  if (warningList().size() < 1000) warningList().emplace_back(msg);
}

struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};

}  // namespace

void installMujocoHandlers() {
  mju_user_error = onError;
  mju_user_warning = onWarning;
}

std::vector<std::string> takeMujocoWarnings() {
  std::lock_guard<std::mutex> lock(warningMutex());
  std::vector<std::string> out;
  out.swap(warningList());
  return out;
}

ModelPtr loadModelFromString(const std::string& xml, const std::string& name) {
  installMujocoHandlers();
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), int(xml.size())) != 0) {
    throw MujocoError("MuJoCo VFS: cannot create " + name);
  }
  const int index = mj_findFileVFS(vfs.get(), name.c_str());
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1024] = {0};
  mjModel* m = mj_loadXML(name.c_str(), vfs.get(), error, sizeof(error));
  if (!m) throw MujocoError("MuJoCo could not compile " + name + ": " + error);
  return ModelPtr(m);
}

DataPtr makeData(const mjModel* model) {
  installMujocoHandlers();
  mjData* d = mj_makeData(model);
  if (!d) throw MujocoError("mj_makeData failed");
  return DataPtr(d);
}

}  // namespace limo::sim::world
