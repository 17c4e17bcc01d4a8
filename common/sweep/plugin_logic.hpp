#pragma once
// The sweep side of plug-in logics (docs/plugins.md): a [[logics]] table of
// kind = "plugin" and the check that pins its build before a campaign starts.
//
//   [[logics]]
//   name = "vertical-only"            # the label in the store, report and plots
//   kind = "plugin"
//   path = "build/libvertical_only.so"  # relative: to the sweep file's folder
//   [logics.parameters]               # handed to the plug-in's create() as a JSON object
//   climb_mps = 5.0
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "sim/job.hpp"

namespace cafarm {

struct Sweep;

// The plug-in of table `logics[i]` (`where` = "logics[i]"): its path as
// written and its parameters as canonical JSON; the name and kind are the
// caller's. Throws SweepError naming the key.
PluginSpec parse_plugin_logic(const toml::table& table, const std::string& where, std::string_view origin);

// Makes each plug-in path absolute (a relative one against `base_dir`), loads
// each plug-in once (ABI version, entry symbol, create() with its
// parameters) and records its file's SHA-256 in the sweep, so every job pins
// that build. Throws SweepError naming the logic and what failed.
void resolve_plugin_logics(Sweep& sweep, const std::string& base_dir, std::string_view origin);

}  // namespace cafarm
