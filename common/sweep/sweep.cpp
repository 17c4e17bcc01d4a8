#include "sweep/sweep.hpp"

#include "core/json_integer.hpp"
#include "logic/logic_factory.hpp"
#include "sweep/plugin_logic.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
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

std::string require_string(const toml::table& t, std::string_view key, const std::string& path,
                           std::string_view origin) {
  const toml::node* node = t.get(key);
  if (node == nullptr) fail(origin, "missing key '" + path + "' (a non-empty string)");
  if (!node->is_string() || node->as_string()->get().empty()) fail(origin, "'" + path + "' must be a non-empty string");
  return node->as_string()->get();
}

// The value of `node` for field `f`, in SI; refuses a wrong type or a value out of range.
template <class S>
double field_value(const params::Field<S>& f, const toml::node& node, const std::string& path, std::string_view origin) {
  using params::Type;
  double v = 0.0;
  switch (f.type) {
    case Type::boolean:
      if (!node.is_boolean()) fail(origin, "'" + path + "' must be true or false");
      return node.as_boolean()->get() ? 1.0 : 0.0;
    case Type::choice:
      if (node.is_string())
        for (std::size_t i = 0; i < f.choices.size(); ++i)
          if (f.choices[i] == node.as_string()->get()) return static_cast<double>(i);
      fail(origin, "'" + path + "' must be one of " + f.range_text());
    case Type::integer:
      if (!node.is_integer()) fail(origin, "'" + path + "' must be an integer in " + f.range_text());
      v = static_cast<double>(node.as_integer()->get());
      break;
    case Type::number:
      if (!node.is_number()) fail(origin, "'" + path + "' must be a number in " + f.range_text());
      v = node.is_integer() ? static_cast<double>(node.as_integer()->get()) : node.as_floating_point()->get();
      v *= f.unit.si;  // units at the edge: the key names the unit it is given in
      break;
  }
  const std::string problem = f.check(v, path.substr(0, path.size() - f.key.size()));
  if (!problem.empty()) fail(origin, problem);
  return v;
}

// The keys of `table` (dotted keys are nested tables in TOML) onto `s`
// through registry `r`; `path` prefixes the keys in messages, `skip` names
// keys the caller reads itself. Unknown keys are refused, naming the key of
// the same name in the right unit when there is one.
template <class S>
void apply_table(const toml::table& table, const params::Registry<S>& r, S& s, const std::string& key_prefix,
                 const std::string& path, std::initializer_list<std::string_view> skip, std::string_view origin,
                 std::string_view where_listed) {
  for (const auto& [k, node] : table) {
    const std::string key = key_prefix + std::string(k.str());
    bool skipped = false;
    for (auto name : skip) skipped = skipped || (key_prefix.empty() && k.str() == name);
    if (skipped) continue;
    if (node.is_table()) {
      bool prefix = false;
      for (const auto& f : r.fields()) prefix = prefix || f.key.rfind(key + ".", 0) == 0;
      if (prefix) {
        apply_table(*node.as_table(), r, s, key + ".", path, {}, origin, where_listed);
        continue;
      }
    }
    const params::Field<S>* f = r.find(key);
    if (f == nullptr) {
      std::vector<std::string> others;
      if (key_prefix.empty())
        for (auto name : skip) others.emplace_back(name);
      const std::string hint = r.unknown_key_hint(key, path, others);
      fail(origin, "unknown key '" + path + key + "'" + (hint.empty() ? "" : ": " + hint) + " (the keys allowed here: " +
                       std::string(where_listed) + ")");
    }
    f->set(s, field_value(*f, node, path + key, origin));
  }
}

ConditionSpec parse_condition(const toml::table& t, const std::string& path, std::string_view origin) {
  ConditionSpec c;
  c.name = require_string(t, "name", path + ".name", origin);
  apply_table(t, condition_registry(), c, "", path + ".", {"name", "surveillance", "intruder"}, origin,
              "name, the condition keys, surveillance.*, intruder.*; docs/parameters.md");
  // Noise is on when a level is given, unless `noise` says otherwise.
  if (t.get("noise") == nullptr) c.noise = c.noise_level > 0.0;
  for (const auto& [model, node] : {std::pair{"surveillance", t.get("surveillance")}, {"intruder", t.get("intruder")}}) {
    if (node == nullptr) continue;
    const std::string where = path + "." + model + ".";
    if (!node->is_table()) fail(origin, "'" + path + "." + model + "' must be a table");
    if (std::string_view(model) == "surveillance")
      apply_table(*node->as_table(), surveillance_registry(), c.surveillance, "", where, {}, origin,
                  "docs/parameters.md, Surveillance");
    else
      apply_table(*node->as_table(), intruder_registry(), c.intruder, "", where, {}, origin,
                  "docs/parameters.md, Intruder");
  }
  return c;
}

// A [[logics]] table: a shorthand (no `kind`: `name` is a shorthand name), a
// kind with its parameters resolved over the kind's defaults, or a plug-in
// (kind "plugin": its spec goes to `plugin`, its file is loaded by load_sweep).
SweepLogic parse_logic_table(const toml::table& t, const std::string& path, std::string_view origin,
                             std::optional<PluginSpec>& plugin) {
  SweepLogic l;
  l.name = require_string(t, "name", path + ".name", origin);
  if (t.get("kind") == nullptr) {
    if (t.size() != 1) fail(origin, "missing key '" + path + ".kind' (none, baseline, deliberative or plugin)");
    return l;  // a shorthand, checked as one by the caller
  }
  const std::string kind = require_string(t, "kind", path + ".kind", origin);
  const auto& kinds = logic_kinds();
  if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end())
    fail(origin, "'" + path + ".kind' = \"" + kind + "\": allowed none, baseline, deliberative, plugin");
  const std::string where = path + ".";
  if (kind == "none") {
    reject_unknown_keys(t, origin, where, {"name", "kind"});
    l.parameters = nlohmann::json::object();
  } else if (kind == "baseline") {
    BaselineParams p;
    apply_table(t, baseline_registry(), p, "", where, {"name", "kind"}, origin,
                "name, kind and the parameters of `cafarm logics --kind baseline`");
    if (const auto errors = p.validate(); !errors.empty()) fail(origin, "'" + path + "': " + joined_messages(errors));
    l.parameters = baseline_registry().to_json(p);
  } else if (kind == "deliberative") {
    DeliberativeParams p;
    apply_table(t, deliberative_registry(), p, "", where, {"name", "kind"}, origin,
                "name, kind and the parameters of `cafarm logics --kind deliberative`");
    if (const auto errors = p.validate(); !errors.empty()) fail(origin, "'" + path + "': " + joined_messages(errors));
    l.parameters = deliberative_registry().to_json(p);
  } else {  // plugin
    try {
      check_logic_name_length(l.name);
    } catch (const std::invalid_argument& e) {
      fail(origin, "'" + path + ".name': " + e.what());
    }
    // A plug-in's label never reads as a built-in logic: a store's logic names stay unambiguous.
    bool builtin = true;
    try {
      validate_logic_name(l.name);
    } catch (const std::invalid_argument&) {
      builtin = false;
    }
    if (builtin)
      fail(origin, "'" + path + ".name' = \"" + l.name + "\" is a built-in logic's name: give the plug-in a name of its own");
    plugin = parse_plugin_logic(t, path, origin);
    l.kind = kind;
    return l;
  }
  l.kind = kind;
  // A table named like a shorthand must be that shorthand: then it is stored
  // and run as the shorthand (the same job specs, byte for byte); a label
  // that spells other parameters would mislead every table of results.
  nlohmann::json shorthand;
  try {
    shorthand = resolve_logic_name(l.name);
  } catch (const std::invalid_argument&) {
    return l;  // a label of its own
  }
  if (shorthand.at("kind") != l.kind || shorthand.at("parameters") != l.parameters)
    fail(origin, "'" + path + ".name' = \"" + l.name + "\" is the shorthand of other parameters than this table's: "
                     "give the table a name of its own");
  l.kind.clear();
  l.parameters = nlohmann::json();
  return l;
}

}  // namespace

JobSpec Sweep::job(std::uint64_t job) const {
  const JobNumbering n = numbering();
  JobSpec spec;
  spec.campaign_seed = seed;
  spec.condition = conditions.at(n.condition(job));
  const SweepLogic& logic = logics.at(n.logic(job));
  spec.logic = logic.name;
  if (logic.kind == "plugin") {
    spec.plugin = plugins.at(logic.name);
  } else {
    spec.logic_kind = logic.kind;
    spec.logic_parameters = logic.parameters;
  }
  spec.encounter_index = n.encounter(job);
  spec.step_s = step_s;
  return spec;
}

CampaignPart parse_campaign_part(std::string_view text, std::uint64_t encounter_count, std::string_view field) {
  const std::string allowed = "K/N with 1 <= K <= N <= " + std::to_string(encounter_count) +
                              " (the sweep's encounter count: no part may be empty)";
  auto refuse = [&] { throw SweepError(std::string(field) + ": '" + std::string(text) + "': expected " + allowed); };
  const std::size_t slash = text.find('/');
  if (slash == std::string_view::npos) refuse();
  auto number = [&](std::string_view digits) {
    if (digits.empty() || digits.size() > 9 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      refuse();
    return static_cast<std::uint64_t>(std::stoull(std::string(digits)));
  };
  CampaignPart part;
  part.index = number(text.substr(0, slash));
  part.count = number(text.substr(slash + 1));
  if (!part.valid_for(encounter_count)) refuse();
  return part;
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
    fail(origin, "missing key 'logics' (a non-empty array of logic names such as \"none\" or \"CAS-30-500\", "
                 "or [[logics]] tables; docs/sweeps.md)");
  std::set<std::string> seen;
  i = 0;
  for (const auto& node : *logics->as_array()) {
    const std::string path = "logics[" + std::to_string(i++) + "]";
    SweepLogic logic;
    std::optional<PluginSpec> plugin;
    if (node.is_table()) {
      logic = parse_logic_table(*node.as_table(), path, origin, plugin);
    } else {
      if (!node.is_string() || node.as_string()->get().empty())
        fail(origin, "'" + path + "' must be a logic name string or a table");
      logic.name = node.as_string()->get();
    }
    if (plugin) {
      if (!seen.insert(logic.name).second) fail(origin, "'" + path + ".name' = \"" + logic.name + "\" is listed twice");
      sweep.plugins[logic.name] = std::move(*plugin);
      sweep.logics.push_back(std::move(logic));
      continue;
    }
    // A shorthand is checked against the logic factory when the job is validated, and so is a table.
    JobSpec probe;
    probe.logic = logic.name;
    probe.logic_kind = logic.kind;
    probe.logic_parameters = logic.parameters;
    probe.condition = sweep.conditions.front();
    try {
      validate(probe);
    } catch (const std::invalid_argument& e) {
      fail(origin, "'" + path + "': " + e.what());
    }
    if (!seen.insert(logic.name).second) fail(origin, "'" + path + "' = \"" + logic.name + "\" is listed twice");
    sweep.logics.push_back(std::move(logic));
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
  check_job_spec_sizes(sweep, origin);
  return sweep;
}

void check_job_spec_sizes(const Sweep& sweep, std::string_view origin) {
  // The last encounter's spec: the longest index of each (condition, logic).
  for (std::size_t c = 0; c < sweep.conditions.size(); ++c) {
    for (std::size_t l = 0; l < sweep.logics.size(); ++l) {
      const JobNumbering n = sweep.numbering();
      const std::uint64_t job = n.job(n.group_of(c, l), sweep.encounter_count - 1);
      const std::size_t size = nlohmann::json(sweep.job(job)).dump().size();
      if (size > kMaxJobSpecText)
        fail(origin, "logic '" + sweep.logics[l].name + "' under condition '" + sweep.conditions[c].name.substr(0, 60) +
                         (sweep.conditions[c].name.size() > 60 ? "...'" : "'") + ": its job spec is " +
                         std::to_string(size) + " bytes of JSON, a worker reads at most " +
                         std::to_string(kMaxJobSpecText) +
                         " (shorten the condition's name, or the plug-in's path or parameters)");
    }
  }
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
  // A shorthand or a plug-in as its name (the stored JSON of shipped sweeps is
  // unchanged; a plug-in's spec is under "plugins"), a table as an object.
  j["logics"] = nlohmann::json::array();
  for (const SweepLogic& l : sweep.logics) {
    if (l.kind.empty() || l.kind == "plugin")
      j["logics"].push_back(l.name);
    else
      j["logics"].push_back({{"name", l.name}, {"kind", l.kind}, {"parameters", l.parameters}});
  }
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
  if (const auto it = j.find("plugins"); it != j.end()) s.plugins = it->get<std::map<std::string, PluginSpec>>();
  for (const nlohmann::json& l : j.at("logics")) {
    if (l.is_string())
      s.logics.push_back({l.get<std::string>(), s.plugins.count(l.get<std::string>()) ? "plugin" : "", nlohmann::json()});
    else
      s.logics.push_back({l.at("name").get<std::string>(), l.at("kind").get<std::string>(), l.at("parameters")});
  }
  return s;
}

std::vector<std::string> Sweep::logic_names() const {
  std::vector<std::string> names;
  for (const SweepLogic& l : logics) names.push_back(l.name);
  return names;
}

nlohmann::json Sweep::resolved_logic(std::size_t l) const {
  const SweepLogic& logic = logics.at(l);
  if (logic.kind.empty()) return resolve_logic_name(logic.name);
  if (logic.kind == "plugin") {
    const PluginSpec& p = plugins.at(logic.name);
    return {{"kind", "plugin"},
            {"parameters", {{"path", p.path}, {"sha256", p.sha256}, {"parameters", nlohmann::json::parse(p.parameters_json)}}}};
  }
  return {{"kind", logic.kind}, {"parameters", logic.parameters}};
}

DigestLabels Sweep::digest_labels() const {
  DigestLabels labels;
  labels.seed = seed;
  labels.encounter_count = encounter_count;
  labels.step_s = step_s;
  for (const ConditionSpec& c : conditions)
    labels.conditions.push_back({c.name, c.field_of_regard, c.noise, c.noise_level, c.roll_stabilised_for,
                                 c.intruder_disturbance, c.resolved_parameters()});
  for (std::size_t l = 0; l < logics.size(); ++l) {
    nlohmann::json resolved = resolved_logic(l);
    labels.logics.push_back(DigestLabels::logic(logics[l].name, resolved.at("kind"), resolved.at("parameters")));
  }
  return labels;
}

}  // namespace cafarm
