#pragma once
// Where cafarm finds the files it reads at run time: the encounter-model
// tables, the planner's case set (data/), and the DDS configurations
// (deploy/dds/), and the scripts cafarm runs (tools/: the report's figures).
// Looked up once per process, in this order:
//   1. $CAFARM_DATA_DIR, when set (it must hold encounter/icao-sem-default.toml);
//   2. <prefix>/share/cafarm beside an installed binary <prefix>/bin/<exe>
//      (`cmake --install`), with the DDS files in <prefix>/share/cafarm/dds
//      and the scripts in <prefix>/share/cafarm/tools;
//   3. the source tree's data/, deploy/dds/ and tools/, for a binary in the build tree
//      it was built in (and only there: an installed binary never reads the
//      source tree, so moving or hiding it cannot change what it runs);
//   4. <configured prefix>/share/cafarm (CMAKE_INSTALL_PREFIX at build time),
//      for a user's program linking the installed cafarm::sim elsewhere.
// Nothing found: std::runtime_error naming every place tried.
#include <string>

namespace cafarm {

struct DataLocation {
  std::string data_dir;  // holds encounter/, planner/
  std::string dds_dir;   // holds loopback.xml, lan.xml (may be empty: none found)
  std::string tools_dir; // holds report/report.py (may be empty: none found)
  std::string found_by;  // "CAFARM_DATA_DIR", "installed", "build tree", "install prefix"
};
const DataLocation& data_location();

// data_location().data_dir + "/" + relative.
std::string data_path(const std::string& relative);

}  // namespace cafarm
