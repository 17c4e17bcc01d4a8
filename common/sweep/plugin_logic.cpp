#include "sweep/plugin_logic.hpp"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "logic/plugin/plugin_logic.hpp"
#include "sweep/sweep.hpp"

namespace cafarm {

namespace {

[[noreturn]] void fail(std::string_view origin, const std::string& message) {
  throw SweepError(std::string(origin) + ": " + message);
}

// A TOML value as JSON; dates and times have no JSON form and are refused.
nlohmann::json to_json_value(const toml::node& node, const std::string& where, std::string_view origin) {
  if (const auto* t = node.as_table()) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [key, value] : *t)
      out[std::string(key.str())] = to_json_value(value, where + "." + std::string(key.str()), origin);
    return out;
  }
  if (const auto* a = node.as_array()) {
    nlohmann::json out = nlohmann::json::array();
    std::size_t i = 0;
    for (const auto& value : *a) out.push_back(to_json_value(value, where + "[" + std::to_string(i++) + "]", origin));
    return out;
  }
  if (const auto* s = node.as_string()) return s->get();
  if (const auto* i = node.as_integer()) return i->get();
  if (const auto* f = node.as_floating_point()) {
    if (!std::isfinite(f->get())) fail(origin, "'" + where + "' is not finite: JSON has no such number");
    return f->get();
  }
  if (const auto* b = node.as_boolean()) return b->get();
  fail(origin, "'" + where + "' is a date or time: allowed in plug-in parameters are strings, numbers, booleans, arrays and tables");
}

}  // namespace

PluginSpec parse_plugin_logic(const toml::table& table, const std::string& where, std::string_view origin) {
  for (const auto& [key, value] : table) {
    const std::string_view k = key.str();
    if (k != "name" && k != "kind" && k != "path" && k != "parameters")
      fail(origin, "unknown key '" + where + "." + std::string(k) +
                       "' (allowed for kind = \"plugin\": name, kind, path, [" + where + ".parameters])");
  }
  PluginSpec plugin;
  const toml::node* path = table.get("path");
  if (path == nullptr || !path->is_string() || path->as_string()->get().empty())
    fail(origin, "'" + where + ".path' must be the plug-in's file (a non-empty string)");
  plugin.path = path->as_string()->get();
  if (plugin.path.size() > kMaxPluginPathLength)
    fail(origin, "'" + where + ".path' has " + std::to_string(plugin.path.size()) + " characters: allowed at most " +
                     std::to_string(kMaxPluginPathLength));
  if (const toml::node* parameters = table.get("parameters")) {
    if (!parameters->is_table()) fail(origin, "'" + where + ".parameters' must be a table");
    plugin.parameters_json = to_json_value(*parameters, where + ".parameters", origin).dump();
  }
  if (plugin.parameters_json.size() > kMaxPluginParametersLength)
    fail(origin, "'" + where + ".parameters' is " + std::to_string(plugin.parameters_json.size()) +
                     " characters as JSON: allowed at most " + std::to_string(kMaxPluginParametersLength));
  return plugin;
}

void resolve_plugin_logics(Sweep& sweep, const std::string& base_dir, std::string_view origin) {
  for (auto& [name, plugin] : sweep.plugins) {
    std::filesystem::path p(plugin.path);
    if (p.is_relative()) p = std::filesystem::absolute(std::filesystem::path(base_dir.empty() ? "." : base_dir) / p);
    plugin.path = p.lexically_normal().string();
    if (plugin.path.size() > kMaxPluginPathLength)
      fail(origin, "logic '" + name + "': the plug-in's absolute path has " + std::to_string(plugin.path.size()) +
                       " characters: allowed at most " + std::to_string(kMaxPluginPathLength));
    try {
      plugin.sha256 = check_plugin(plugin.path, plugin.parameters_json);
    } catch (const std::exception& e) {
      fail(origin, "logic '" + name + "': " + e.what());
    }
  }
  check_job_spec_sizes(sweep, origin);  // the absolute paths are longer
}

}  // namespace cafarm
