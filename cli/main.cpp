// cafarm: Monte Carlo evaluation of UAV collision avoidance logics.
// main only assembles the subcommands; each lives in its own file.
#include <CLI/CLI.hpp>

#include "core/allocator.hpp"

#include <exception>
#include <string>

#include "commands.hpp"
#include "core/build_info.hpp"
#include "core/data_dir.hpp"
#ifdef CAFARM_WITH_FARM
#include "farm_commands.hpp"
#endif

namespace {
constexpr int kExitUsage = 2;  // README, "Exit status"
}  // namespace

int main(int argc, char** argv) {
  cafarm::keep_freed_memory();  // core/allocator.hpp
  CLI::App app{
      "cafarm: a Monte Carlo farm for evaluating collision avoidance logics of unmanned aircraft\n"
      "(ICAO standard encounter model, Jetstream 31 host, surveillance and tracking, baseline\n"
      "and planning logics; thesis reproduction). See README.md and docs/."};
  app.set_version_flag("--version", [] {
    std::string v = "cafarm " + cafarm::cafarm_build();
    v += "\ncompiled by " + std::string(cafarm::cafarm_compiler()) + " with " + cafarm::cafarm_code_flags();
    try {
      const cafarm::DataLocation& d = cafarm::data_location();
      v += "\ndata: " + d.data_dir + " (" + d.found_by + ")";
    } catch (const std::exception& e) {
      v += "\ndata: not found: " + std::string(e.what());
    }
    return v;
  });
  app.require_subcommand(1);
  cafarm::cli::add_simulate_command(app);
  cafarm::cli::add_planner_commands(app);
  cafarm::cli::add_trace_command(app);
  cafarm::cli::add_logics_command(app);
#ifdef CAFARM_WITH_FARM
  cafarm::add_farm_commands(app);
#endif
  // An unknown command is named as such (CLI11 would only say a subcommand is required).
  if (argc > 1 && argv[1][0] != '-') {
    std::string known;
    bool found = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      found = found || sub->get_name() == argv[1];
      known += (known.empty() ? "" : ", ") + sub->get_name();
    }
    if (!found) {
      cafarm::cli::print_error(std::string("unknown command '") + argv[1] + "'; the commands are: " + known +
                               " (cafarm --help)");
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // the command has already said what went wrong
  } catch (const CLI::ParseError& e) {
    // Help and --version are CLI11's exit 0; every other parse error (a bad
    // flag, a value out of range, a missing argument, a file named that does
    // not exist) is a usage error: 2, not CLI11's own codes above 100 (README, "Exit status").
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitUsage;
  } catch (const std::exception& e) {
    cafarm::cli::print_error(e.what());
    return 1;
  }
  return 0;
}
