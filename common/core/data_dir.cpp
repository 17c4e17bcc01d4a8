#include "core/data_dir.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#ifndef CAFARM_SOURCE_DATA_DIR
#define CAFARM_SOURCE_DATA_DIR ""
#endif
#ifndef CAFARM_SOURCE_DDS_DIR
#define CAFARM_SOURCE_DDS_DIR ""
#endif
#ifndef CAFARM_SOURCE_TOOLS_DIR
#define CAFARM_SOURCE_TOOLS_DIR ""
#endif
#ifndef CAFARM_BUILD_BIN_DIR
#define CAFARM_BUILD_BIN_DIR ""
#endif
#ifndef CAFARM_CONFIGURED_DATA_DIR
#define CAFARM_CONFIGURED_DATA_DIR ""
#endif

namespace cafarm {

namespace {

namespace fs = std::filesystem;

// The file every data directory must hold (what the models cannot run without).
constexpr const char* kMarker = "encounter/icao-sem-default.toml";

bool holds_data(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / kMarker, ec);
}

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

bool same_dir(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return !a.empty() && !b.empty() && fs::equivalent(a, b, ec);
}

std::string existing_dir_or_empty(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) ? dir.string() : std::string();
}

DataLocation locate() {
  const fs::path exe_dir = executable_dir();
  const fs::path installed = exe_dir.empty() ? fs::path() : exe_dir.parent_path() / "share" / "cafarm";
  const bool in_build_tree = same_dir(exe_dir, CAFARM_BUILD_BIN_DIR);
  // The binary's own DDS files, whatever the data directory.
  const std::string own_dds = in_build_tree ? existing_dir_or_empty(CAFARM_SOURCE_DDS_DIR)
                                            : existing_dir_or_empty(installed / "dds");
  const std::string own_tools = in_build_tree ? existing_dir_or_empty(CAFARM_SOURCE_TOOLS_DIR)
                                              : existing_dir_or_empty(installed / "tools");

  if (const char* env = std::getenv("CAFARM_DATA_DIR"); env != nullptr && *env != '\0') {
    if (!holds_data(env))
      throw std::runtime_error(std::string("CAFARM_DATA_DIR = ") + env + ": not a cafarm data directory (no " +
                               kMarker + " in it); unset it or point it at <prefix>/share/cafarm or the source tree's data/");
    const std::string env_dds = existing_dir_or_empty(fs::path(env) / "dds");
    const std::string env_tools = existing_dir_or_empty(fs::path(env) / "tools");
    return DataLocation{env, env_dds.empty() ? own_dds : env_dds, env_tools.empty() ? own_tools : env_tools,
                        "CAFARM_DATA_DIR"};
  }
  if (!installed.empty() && holds_data(installed)) return DataLocation{installed.string(), own_dds, own_tools, "installed"};
  if (in_build_tree && holds_data(CAFARM_SOURCE_DATA_DIR))
    return DataLocation{CAFARM_SOURCE_DATA_DIR, own_dds, own_tools, "build tree"};
  // A program of the user's linking the installed library, elsewhere: the prefix cafarm was configured for.
  const fs::path configured = CAFARM_CONFIGURED_DATA_DIR;
  if (!in_build_tree && holds_data(configured))
    return DataLocation{configured.string(), existing_dir_or_empty(configured / "dds"),
                        existing_dir_or_empty(configured / "tools"), "install prefix"};
  throw std::runtime_error("cafarm cannot find its data (" + std::string(kMarker) + "): looked in $CAFARM_DATA_DIR (unset), " +
                           (installed.empty() ? std::string("<prefix>/share/cafarm") : installed.string()) +
                           (in_build_tree ? std::string(", ") + CAFARM_SOURCE_DATA_DIR : std::string()) + ", " +
                           configured.string() + "; install cafarm (cmake --install) or set CAFARM_DATA_DIR");
}

}  // namespace

const DataLocation& data_location() {
  static const DataLocation location = locate();
  return location;
}

std::string data_path(const std::string& relative) { return data_location().data_dir + "/" + relative; }

}  // namespace cafarm
