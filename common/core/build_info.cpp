#include "core/build_info.hpp"

// Set for this file alone by common/CMakeLists.txt, so a new commit recompiles nothing else.
#ifndef CAFARM_VERSION
#define CAFARM_VERSION "unknown"
#endif
#ifndef CAFARM_GIT_COMMIT
#define CAFARM_GIT_COMMIT "unknown"
#endif

namespace cafarm {

const char* cafarm_version() { return CAFARM_VERSION; }
const char* cafarm_git_commit() { return CAFARM_GIT_COMMIT; }
const std::string& cafarm_build() {
  static const std::string text = std::string(CAFARM_VERSION) + " (git " + CAFARM_GIT_COMMIT + ")";
  return text;
}

}  // namespace cafarm
