#pragma once
// Subcommands of the `cafarm` command line. Each registers itself on the app;
// the work is done by the libraries (common/, idl/, schema/, coordinator/, worker/).
#include <CLI/CLI.hpp>

namespace cafarm::cli {

// `cafarm simulate`: in-process evaluation (cli/simulate.cpp).
void add_simulate_command(CLI::App& app);

// `cafarm plan` and `cafarm bench planner` (cli/planner.cpp).
void add_planner_commands(CLI::App& app);

// `cafarm trace`: one job's time history (cli/trace.cpp).
void add_trace_command(CLI::App& app);

// `cafarm logics`: logic kinds and their parameters (cli/logics.cpp).
void add_logics_command(CLI::App& app);

// Prints "cafarm: error: <message>" to stderr; the caller returns non-zero.
void print_error(const std::string& message);

}  // namespace cafarm::cli
