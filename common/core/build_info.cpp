#include "core/build_info.hpp"

// The commit comes from the header cmake/build_id.cmake writes at build time;
// the rest is set for this file alone by common/CMakeLists.txt, so a new
// commit recompiles nothing else.
#if __has_include("cafarm_build_id.h")
#include "cafarm_build_id.h"
#endif
#ifndef CAFARM_VERSION
#define CAFARM_VERSION "unknown"
#endif
#ifndef CAFARM_GIT_COMMIT
#define CAFARM_GIT_COMMIT "unknown"
#endif
#ifndef CAFARM_COMPILER
#define CAFARM_COMPILER "unknown"
#endif
#ifndef CAFARM_CODE_FLAGS
#define CAFARM_CODE_FLAGS "unknown"
#endif
#ifndef CAFARM_FLAGS_HASH
#define CAFARM_FLAGS_HASH "unknown"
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
