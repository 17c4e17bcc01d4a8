#pragma once
// Farm subcommands of `cafarm` (cli/farm_commands.cpp): run, coordinator,
// worker, resume, status, query, digest, report. Built when the farm is
// (CAFARM_WITH_FARM); errors are thrown as std::exception and printed by main
// as "cafarm: error: <message>" with exit status 1.
#include <CLI/CLI.hpp>

#include <cstdint>

#include "store.hpp"

namespace cafarm {

void add_farm_commands(CLI::App& app);

// The campaign a command works on: `requested` when > 0 (it must exist), else
// the latest (unfinished) one; throws naming the database when there is none.
std::int64_t pick_campaign(const store::Store& s, std::int64_t requested, bool unfinished_only);

}  // namespace cafarm
