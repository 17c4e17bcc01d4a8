#pragma once
// The reference of every model parameter, rendered from the registries
// (core/param_registry.hpp): docs/parameters.md is this text, checked in and
// tested to be current (tests/unit/sweep/parameters_doc_test.cpp); `cafarm
// logics` prints parts of it.
#include <string>

namespace cafarm {

// The whole page (`cafarm logics --markdown > docs/parameters.md`).
std::string parameters_markdown();

// The parameter table of one logic kind ("none", "baseline", "deliberative",
// "plugin"); throws std::invalid_argument for another kind.
std::string logic_kind_parameters(const std::string& kind);

// A shorthand name resolved as a [[logics]] table to paste into a sweep: the
// kind and every key in its own unit, each value written so that it reads
// back as the very SI value (the table named as the shorthand is the
// shorthand, sweeps.md); throws std::invalid_argument for an unknown name.
std::string logic_table_toml(const std::string& name);

// One line per logic kind: the kind and what it is.
std::string logic_kinds_text();

}  // namespace cafarm
