#pragma once
// A collision avoidance logic compiled outside cafarm: a shared object with
// the C ABI of cafarm/logic_plugin.h, loaded with dlopen (docs/plugins.md).
//
// Each process loads a plug-in file once and keeps it loaded: a job stats the
// file and re-hashes it only when its identity (device, inode, size, mtime)
// changed, so a file replaced under a running worker is noticed and its
// hash compared again. A file whose hash differs from the one the campaign
// pinned is refused before it is loaded. What is loaded is a private copy
// (a memfd) of the bytes that were hashed, so a file rewritten in place
// later changes nothing in a process that loaded it.
#include <memory>
#include <string>
#include <vector>

#include "logic/logic.hpp"

namespace cafarm {

// The hex SHA-256 of a file; throws std::runtime_error naming the file.
std::string file_sha256(const std::string& path);

// From now on this process loads plug-ins only from files inside
// `directories` (a worker's --plugin-dir flags, issue 26 item 3): a plug-in
// path is resolved with realpath (symbolic links, "..") and refused, naming
// the rule and the directories, unless it lies inside one of them, resolved
// too. Without a call every path is allowed (`simulate` and the coordinator
// load the sweep their operator gave). Throws std::runtime_error naming a
// directory that does not exist.
void restrict_plugin_directories(const std::vector<std::string>& directories);

// A fresh logic instance of the plug-in at `path`, made by its create() from
// `parameters_json` (a JSON object). With a non-empty `expected_sha256` the
// file's hash must equal it. Throws std::runtime_error, the message starting
// with "plug-in <path>: ", when the file is missing or unreadable, its hash
// differs ("expected <a>, found <b>"), dlopen fails, the entry symbol is
// missing, its ABI version or table size differs from this cafarm's, or
// create() refuses the parameters (with the plug-in's last_error()).
// Thread-safe.
std::unique_ptr<CollisionAvoidanceLogic> make_plugin_logic(const std::string& path, const std::string& parameters_json,
                                                           const std::string& expected_sha256);

// What a sweep or `simulate` checks before a campaign starts: loads the
// plug-in, makes one instance from the parameters and returns the file's
// SHA-256 (the campaign pins it). Throws as make_plugin_logic does.
std::string check_plugin(const std::string& path, const std::string& parameters_json);

}  // namespace cafarm
