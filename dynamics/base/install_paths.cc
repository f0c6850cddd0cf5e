#include "ecotraj/dynamics/base/install_paths.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>

namespace ecotraj {

std::string ShareDirectory() {
  namespace fs = std::filesystem;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&ShareDirectory), &info) != 0 && info.dli_fname) {
    std::error_code ec;
    const fs::path image = fs::weakly_canonical(fs::path(info.dli_fname), ec);
    if (!ec) {
      const fs::path share =
          (image.parent_path() / ECOTRAJ_LIB_TO_SHARE / "ecotraj").lexically_normal();
      if (fs::is_directory(share, ec)) return share.string();
    }
  }
  return ECOTRAJ_BUILD_SHARE_DIR;
}

std::string DataDirectory(const char* variable, const std::string& sub) {
  if (const char* env = std::getenv(variable); env && *env) return env;
  return ShareDirectory() + "/" + sub;
}

}  // namespace ecotraj
