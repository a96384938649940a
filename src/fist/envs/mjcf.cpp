#include "fist/envs/mjcf.h"

#include <mujoco/mujoco.h>

#include <cstring>
#include <memory>

#include "fist/common/error.h"

namespace fist {

mjModel_* compile_mjcf(const std::string& xml, const std::string& what) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* filename = "model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), filename, static_cast<int>(xml.size())) != 0)
    throw Error("MuJoCo: cannot create the in-memory model file for " + what);
  const int index = mj_findFileVFS(vfs.get(), filename);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* model = mj_loadXML(filename, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!model) throw Error("MuJoCo could not compile " + what + ": " + error);
  return model;
}

}  // namespace fist
