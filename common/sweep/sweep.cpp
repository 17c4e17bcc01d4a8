#include "sweep/sweep.hpp"

#include "core/json_integer.hpp"
#include "logic/logic_factory.hpp"
#include "sweep/plugin_logic.hpp"

#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include <toml++/toml.h>

namespace cafarm {

namespace {

[[noreturn]] void fail(std::string_view origin, const std::string& message) {
  throw SweepError(std::string(origin) + ": " + message);
}

void reject_unknown_keys(const toml::table& table, std::string_view origin, const std::string& where,
                         std::initializer_list<std::string_view> allowed) {
  for (const auto& [key, value] : table) {
    bool known = false;
    for (auto a : allowed) known = known || key.str() == a;
    if (!known) {
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(origin, "unknown key '" + where + std::string(key.str()) + "' (allowed here: " + list + ")");
    }
  }
}

const toml::table& require_table(const toml::table& parent, std::string_view key, std::string_view origin) {
  const toml::node* node = parent.get(key);
  if (node == nullptr) fail(origin, "missing table [" + std::string(key) + "]");
  if (!node->is_table()) fail(origin, "'" + std::string(key) + "' must be a table");
  return *node->as_table();
}

std::int64_t require_integer(const toml::table& t, std::string_view key, const std::string& path,
                             std::int64_t lo, std::int64_t hi, std::string_view origin) {
  const toml::node* node = t.get(key);
  if (node == nullptr) fail(origin, "missing key '" + path + "' (an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "])");
  if (!node->is_integer()) fail(origin, "'" + path + "' must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  const std::int64_t v = node->as_integer()->get();
  if (v < lo || v > hi)
    fail(origin, "'" + path + "' = " + std::to_string(v) + " is out of range: allowed [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return v;
}

std::string format_number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

double optional_number(const toml::table& t, std::string_view key, const std::string& path, double fallback,
                       double lo, double hi, bool lo_open, std::string_view origin) {
  const toml::node* node = t.get(key);
  const std::string range = std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) + "]";
  if (node == nullptr) return fallback;
  if (!node->is_number()) fail(origin, "'" + path + "' must be a number in " + range);
  const double v = node->is_integer() ? static_cast<double>(node->as_integer()->get()) : node->as_floating_point()->get();
  if (!(lo_open ? v > lo : v >= lo) || !(v <= hi))
    fail(origin, "'" + path + "' = " + format_number(v) + " is out of range: allowed " + range);
  return v;
}

bool optional_bool(const toml::table& t, std::string_view key, const std::string& path, bool fallback,
                   std::string_view origin) {
  const toml::node* node = t.get(key);
  if (node == nullptr) return fallback;
  if (!node->is_boolean()) fail(origin, "'" + path + "' must be true or false");
  return node->as_boolean()->get();
}

std::string require_string(const toml::table& t, std::string_view key, const std::string& path,
                           std::string_view origin) {
  const toml::node* node = t.get(key);
  if (node == nullptr) fail(origin, "missing key '" + path + "' (a non-empty string)");
  if (!node->is_string() || node->as_string()->get().empty()) fail(origin, "'" + path + "' must be a non-empty string");
  return node->as_string()->get();
}

ConditionSpec parse_condition(const toml::table& t, const std::string& path, std::string_view origin) {
  reject_unknown_keys(t, origin, path + ".",
                      {"name", "field_of_regard", "noise", "noise_level", "roll_stabilised_for", "intruder_disturbance"});
  ConditionSpec c;
  c.name = require_string(t, "name", path + ".name", origin);
  c.field_of_regard = optional_bool(t, "field_of_regard", path + ".field_of_regard", false, origin);
  c.noise_level = optional_number(t, "noise_level", path + ".noise_level", 0.0, 0.0, 100.0, false, origin);
  c.noise = optional_bool(t, "noise", path + ".noise", c.noise_level > 0.0, origin);
  c.roll_stabilised_for = optional_bool(t, "roll_stabilised_for", path + ".roll_stabilised_for", false, origin);
  c.intruder_disturbance = optional_bool(t, "intruder_disturbance", path + ".intruder_disturbance", false, origin);
  return c;
}

}  // namespace

JobSpec Sweep::job(std::uint64_t job) const {
  const std::uint64_t per_condition = encounter_count * logics.size();
  JobSpec spec;
  spec.campaign_seed = seed;
  spec.condition = conditions.at(job / per_condition);
  spec.logic = logics.at((job % per_condition) / encounter_count);
  spec.encounter_index = job % encounter_count;
  spec.step_s = step_s;
  if (!plugins.empty())
    if (const auto it = plugins.find(spec.logic); it != plugins.end()) spec.plugin = it->second;
  return spec;
}

Sweep parse_sweep(std::string_view toml_text, std::string_view origin) {
  // The TOML parser recurses into dotted keys and nested tables: a
  // 50,000-component header overflowed its stack (issue 13). Sweep files are
  // small and shallow; refuse what no sweep needs before parsing.
  constexpr std::size_t kMaxBytes = 1 << 20, kMaxLine = 4096, kMaxDepth = 32;
  if (toml_text.size() > kMaxBytes)
    fail(origin, std::to_string(toml_text.size()) + " bytes: a sweep file may have at most " + std::to_string(kMaxBytes));
  std::size_t line = 1, line_start = 0;
  for (std::size_t i = 0; i <= toml_text.size(); ++i) {
    if (i < toml_text.size() && toml_text[i] != '\n') continue;
    const std::string_view text = toml_text.substr(line_start, i - line_start);
    if (text.size() > kMaxLine)
      fail(origin, "line " + std::to_string(line) + " has " + std::to_string(text.size()) +
                       " characters: allowed at most " + std::to_string(kMaxLine));
    // Brackets and braces outside strings, and the dots of the key (before
    // the '='; a number's decimal point is not a key), bound how deep the parser goes.
    std::size_t depth = 0;
    char quote = 0;
    bool in_value = false;
    for (char c : text) {
      if (quote != 0) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#') {
        break;
      } else if (c == '=') {
        in_value = true;
      } else if (c == '[' || c == '{' || (c == '.' && !in_value)) {
        ++depth;
      }
    }
    if (depth > kMaxDepth)
      fail(origin, "line " + std::to_string(line) + " nests " + std::to_string(depth) +
                       " keys or tables deep: allowed at most " + std::to_string(kMaxDepth));
    ++line;
    line_start = i + 1;
  }
  toml::table root;
  try {
    root = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << "not valid TOML at line " << e.source().begin.line << ": " << e.description();
    fail(origin, s.str());
  }
  reject_unknown_keys(root, origin, "", {"name", "encounters", "simulation", "conditions", "logics"});
  Sweep sweep;
  sweep.name = require_string(root, "name", "name", origin);

  const toml::table& enc = require_table(root, "encounters", origin);
  reject_unknown_keys(enc, origin, "encounters.", {"count", "seed"});
  sweep.encounter_count = static_cast<std::uint64_t>(require_integer(enc, "count", "encounters.count", 1, 10'000'000, origin));
  sweep.seed = static_cast<std::uint64_t>(
      require_integer(enc, "seed", "encounters.seed", 0, std::numeric_limits<std::int64_t>::max(), origin));

  if (const toml::node* sim = root.get("simulation")) {
    if (!sim->is_table()) fail(origin, "'simulation' must be a table");
    reject_unknown_keys(*sim->as_table(), origin, "simulation.", {"step_s"});
    sweep.step_s = optional_number(*sim->as_table(), "step_s", "simulation.step_s", 0.1, 0.0, 0.5, true, origin);
  }

  const toml::node* conditions = root.get("conditions");
  if (conditions == nullptr || !conditions->is_array_of_tables() || conditions->as_array()->empty())
    fail(origin, "missing [[conditions]]: at least one condition table is required");
  std::set<std::string> names;
  std::size_t i = 0;
  for (const auto& node : *conditions->as_array()) {
    const std::string path = "conditions[" + std::to_string(i++) + "]";
    ConditionSpec c = parse_condition(*node.as_table(), path, origin);
    if (!names.insert(c.name).second) fail(origin, "'" + path + ".name' = \"" + c.name + "\" is used twice: names must be unique");
    sweep.conditions.push_back(std::move(c));
  }

  const toml::node* logics = root.get("logics");
  if (logics == nullptr || !logics->is_array() || logics->as_array()->empty())
    fail(origin, "missing key 'logics' (a non-empty array of logic names such as \"none\" or \"CAS-30-500\")");
  std::set<std::string> seen;
  i = 0;
  if (logics->is_array_of_tables()) {
    // [[logics]] tables: here only kind = "plugin" (sweep/plugin_logic.hpp).
    for (const auto& node : *logics->as_array()) {
      const std::string path = "logics[" + std::to_string(i++) + "]";
      const toml::table& table = *node.as_table();
      std::string name = require_string(table, "name", path + ".name", origin);
      const std::string kind = require_string(table, "kind", path + ".kind", origin);
      if (kind != "plugin")
        fail(origin, "'" + path + ".kind' = \"" + kind +
                         "\": allowed in a [[logics]] table here: \"plugin\" (a built-in logic goes by its name in "
                         "logics = [\"CAS-30-500\", ...])");
      try {
        check_logic_name_length(name);
      } catch (const std::invalid_argument& e) {
        fail(origin, "'" + path + ".name': " + e.what());
      }
      // A plug-in's label never reads as a built-in logic: a store's logic names stay unambiguous.
      bool builtin = true;
      try {
        validate_logic_name(name);
      } catch (const std::invalid_argument&) {
        builtin = false;
      }
      if (builtin)
        fail(origin, "'" + path + ".name' = \"" + name + "\" is a built-in logic's name: give the plug-in a name of its own");
      if (!seen.insert(name).second) fail(origin, "'" + path + ".name' = \"" + name + "\" is listed twice");
      sweep.plugins[name] = parse_plugin_logic(table, path, origin);
      sweep.logics.push_back(std::move(name));
    }
  }
  for (const auto& node : *logics->as_array()) {
    if (logics->is_array_of_tables()) break;  // read above
    const std::string path = "logics[" + std::to_string(i++) + "]";
    if (!node.is_string() || node.as_string()->get().empty()) fail(origin, "'" + path + "' must be a logic name string");
    std::string name = node.as_string()->get();
    // The name itself is checked against the logic factory when the job is validated.
    JobSpec probe;
    probe.logic = name;
    probe.condition = sweep.conditions.front();
    try {
      validate(probe);
    } catch (const std::invalid_argument& e) {
      fail(origin, "'" + path + "': " + e.what());
    }
    if (!seen.insert(name).second) fail(origin, "'" + path + "' = \"" + name + "\" is listed twice");
    sweep.logics.push_back(std::move(name));
  }
  // What one machine can hold: a campaign's results live in memory (simulate)
  // or in the store (~300 bytes a job) and every job is a row of the job table.
  if (sweep.job_count() > kMaxSweepJobs)
    fail(origin, "encounters.count x conditions x logics = " + std::to_string(sweep.job_count()) +
                     " jobs: allowed at most " + std::to_string(kMaxSweepJobs) +
                     " per campaign (split it into several sweeps, e.g. by condition)");
  for (const auto& c : sweep.conditions) {
    JobSpec probe;
    probe.condition = c;
    probe.step_s = sweep.step_s;
    try {
      validate(probe);
    } catch (const std::invalid_argument& e) {
      fail(origin, e.what());
    }
  }
  return sweep;
}

Sweep load_sweep(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SweepError(path + ": cannot open the sweep file");
  std::ostringstream text;
  text << in.rdbuf();
  Sweep sweep = parse_sweep(text.str(), path);
  resolve_plugin_logics(sweep, std::filesystem::path(path).parent_path().string(), path);
  return sweep;
}

std::string sweep_to_json(const Sweep& sweep) {
  nlohmann::json j;
  j["name"] = sweep.name;
  j["encounter_count"] = sweep.encounter_count;
  j["seed"] = sweep.seed;
  j["step_s"] = sweep.step_s;
  j["conditions"] = sweep.conditions;
  j["logics"] = sweep.logics;
  // Only a sweep with plug-ins has the key: every other sweep keeps its stored text.
  if (!sweep.plugins.empty()) j["plugins"] = sweep.plugins;
  return j.dump();
}

Sweep sweep_from_json(const std::string& json) {
  const nlohmann::json j = nlohmann::json::parse(json);
  Sweep s;
  s.name = j.at("name").get<std::string>();
  s.encounter_count = json_integer<std::uint64_t>(j, "encounter_count");
  s.seed = json_integer<std::uint64_t>(j, "seed");
  s.step_s = j.at("step_s").get<double>();
  s.conditions = j.at("conditions").get<std::vector<ConditionSpec>>();
  s.logics = j.at("logics").get<std::vector<std::string>>();
  if (const auto it = j.find("plugins"); it != j.end()) s.plugins = it->get<std::map<std::string, PluginSpec>>();
  return s;
}

}  // namespace cafarm
