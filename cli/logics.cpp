// `cafarm logics`: the logic kinds and their parameters, from the registries
// (the same declarations that parse a sweep's [[logics]] tables).
#include <iostream>
#include <stdexcept>

#include "commands.hpp"
#include "logic/logic_factory.hpp"
#include "sweep/parameters_doc.hpp"

namespace cafarm::cli {

void add_logics_command(CLI::App& app) {
  struct Options {
    std::string kind;
    std::string name;
    bool markdown = false;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "logics",
      "List the logic kinds of a sweep's [[logics]] tables; with --kind, a kind's parameters "
      "(key, unit, default, allowed range, meaning, thesis reference; docs/parameters.md)");
  cmd->add_option("--kind", o->kind, "the parameters of this kind")
      ->check(CLI::IsMember({"none", "baseline", "deliberative", "plugin"}));
  cmd->add_option("--name", o->name,
                  "a shorthand name (e.g. CAS-30-500-TPX) resolved as a [[logics]] table to paste into a sweep "
                  "(every key in its unit)");
  cmd->add_flag("--json", o->json, "with --name: the resolved parameters as JSON (SI, member names), as job specs carry them");
  cmd->add_flag("--markdown", o->markdown, "the whole parameter reference (docs/parameters.md)");
  cmd->callback([o] {
    const int given = !o->kind.empty() + !o->name.empty() + o->markdown;
    if (given > 1) throw CLI::ValidationError("--kind, --name, --markdown", "give at most one");
    if (o->json && o->name.empty()) throw CLI::ValidationError("--json", "only with --name");
    if (o->markdown) {
      std::cout << parameters_markdown();
    } else if (!o->kind.empty()) {
      std::cout << logic_kind_parameters(o->kind);
    } else if (!o->name.empty()) {
      try {
        std::cout << (o->json ? resolve_logic_name(o->name).dump(2) + "\n" : logic_table_toml(o->name));
      } catch (const std::invalid_argument& e) {
        throw CLI::ValidationError("--name", e.what());
      }
    } else {
      std::cout << logic_kinds_text()
                << "\nShorthands in `logics = [...]`: " << logic_name_forms()
                << ".\n`cafarm logics --kind K` lists a kind's parameters.\n";
    }
  });
}

}  // namespace cafarm::cli
