#include "core/build_info.hpp"

// The commit comes from the header cmake/build_id.cmake writes at build time;
// the rest is set for this file alone by common/CMakeLists.txt, so a new
// commit recompiles nothing else. No fallback: a build whose id says
// "unknown" for a part it could not see would match another such build.
#include "cafarm_build_id.h"
#if !defined(CAFARM_VERSION) || !defined(CAFARM_COMPILER) || !defined(CAFARM_CODE_FLAGS) || !defined(CAFARM_FLAGS_HASH)
#error "core/build_info.cpp is compiled with the definitions common/CMakeLists.txt sets for it"
#endif

namespace cafarm {

const char* cafarm_version() { return CAFARM_VERSION; }
const char* cafarm_git_commit() { return CAFARM_GIT_COMMIT; }
const char* cafarm_compiler() { return CAFARM_COMPILER; }
const char* cafarm_code_flags() { return CAFARM_CODE_FLAGS; }
const std::string& cafarm_build() {
  static const std::string text = std::string(CAFARM_VERSION) + " (git " + CAFARM_GIT_COMMIT + ", " + CAFARM_COMPILER +
                                  ", flags " + CAFARM_FLAGS_HASH + ")";
  return text;
}

}  // namespace cafarm
