#include "logic/logic_factory.hpp"

#include "core/validation.hpp"

#include <regex>
#include <utility>
#include <stdexcept>

#include "logic/baseline/baseline_logic.hpp"
#include "logic/deliberative/deliberative_logic.hpp"

namespace cafarm {

const std::string& logic_name_forms() {
  static const std::string forms = [] {
    auto joined = [](const std::vector<std::string>& names, const std::string& prefix = "") {
      std::string out;
      for (const std::string& n : names) out += (out.empty() ? "" : ", ") + prefix + n;
      return out;
    };
    return "allowed logic names: \"none\"; \"CAS-<time threshold s>-<distance threshold ft>\", the reactive logic "
           "(e.g. CAS-30-500, Table 4.4), optionally with \"@<update rate>Hz\" (e.g. CAS-30-500@2Hz); "
           "\"CAS-<t>-<d>-TP\", the deliberative logic of Chapter 6, and \"CAS-<t>-<d>-TPX\", the improved one "
           "(docs/deliberative.md), each optionally with \"@<planning rate>Hz\" (e.g. CAS-30-500-TP@2Hz); "
           "-TP adds ingredients with + and -TPX removes them with ~ (e.g. CAS-30-500-TP+volume, "
           "CAS-30-500-TPX~reactive; ingredients " +
           joined(DeliberativeParams::ingredient_names()) + "), and either takes the extras " +
           joined(DeliberativeParams::extra_names(), "+") + " (e.g. CAS-30-500-TPX+detect10)";
  }();
  return forms;
}

namespace {

// A name no form reads: every form, and the nearest well-formed name when one
// suffix is a slip away ("CAS-30-500-TXP" -> "CAS-30-500-TPX").
[[noreturn]] void refuse_name(const std::string& name) {
  static const std::regex cas(R"(^(CAS-[0-9.]+-[0-9.]+)(.*?)(@[0-9.]+Hz)?$)");
  std::string hint;
  std::smatch m;
  if (std::regex_match(name, m, cas)) {
    // Fewest edits, then the same length ("-TXP" is a swap from "-TPX", a deletion from "-TP").
    std::pair<std::size_t, std::size_t> nearest{3, 0};
    for (const std::string suffix : {"", "-TP", "-TPX"}) {
      const std::string rest = m[2].str();
      const std::pair<std::size_t, std::size_t> d{edit_distance(rest, suffix),
                                                  rest.size() > suffix.size() ? rest.size() - suffix.size()
                                                                              : suffix.size() - rest.size()};
      if (d < nearest) nearest = d, hint = "; did you mean \"" + m[1].str() + suffix + m[3].str() + "\"?";
    }
  }
  throw std::invalid_argument("unknown logic name \"" + name + "\": " + logic_name_forms() + hint);
}

}  // namespace

LogicOutput NoLogic::update(const LogicInput& input) {
  LogicOutput out;
  out.command = input.nominal;
  return out;
}

std::unique_ptr<CollisionAvoidanceLogic> make_logic(const std::string& name, const LogicDefaults& defaults) {
  check_logic_name_length(name);
  if (name == "none") return std::make_unique<NoLogic>();
  if (looks_like_deliberative_name(name)) {
    return std::make_unique<DeliberativeLogic>(DeliberativeParams::from_name(name, defaults.deliberative));
  }
  if (looks_like_baseline_name(name)) {
    if (!matches_baseline_name_form(name)) refuse_name(name);
    // from_name throws with the offending field.
    return std::make_unique<BaselineLogic>(BaselineParams::from_name(name, defaults.baseline));
  }
  refuse_name(name);
}

const std::vector<std::string>& logic_kinds() {
  static const std::vector<std::string> kinds = {"none", "baseline", "deliberative", "plugin"};
  return kinds;
}

namespace {

template <class P>
P params_from_json(const params::Registry<P>& registry, const nlohmann::json& parameters, const P& defaults,
                   const std::string& kind) {
  P p = defaults;
  registry.from_json(parameters, p, kind + " parameters");
  const std::vector<std::string> errors = p.validate();
  if (!errors.empty()) throw std::invalid_argument(kind + " parameters: " + joined_messages(errors));
  return p;
}

[[noreturn]] void unknown_kind(const std::string& kind) {
  throw std::invalid_argument("logic kind \"" + kind + "\": allowed none, baseline, deliberative, plugin");
}

}  // namespace

std::unique_ptr<CollisionAvoidanceLogic> make_logic(const std::string& kind, const nlohmann::json& parameters) {
  if (kind == "none") {
    if (!parameters.empty()) throw std::invalid_argument("logic kind \"none\" takes no parameters");
    return std::make_unique<NoLogic>();
  }
  if (kind == "baseline")
    return std::make_unique<BaselineLogic>(params_from_json(baseline_registry(), parameters, BaselineParams{}, kind));
  if (kind == "deliberative")
    return std::make_unique<DeliberativeLogic>(
        params_from_json(deliberative_registry(), parameters, DeliberativeParams{}, kind));
  if (kind == "plugin")
    throw std::invalid_argument("logic kind \"plugin\" is loaded from its job's plug-in spec (sim/job.hpp PluginSpec), "
                                "not made from parameters");
  unknown_kind(kind);
}

void validate_logic(const std::string& kind, const nlohmann::json& parameters) {
  if (kind == "baseline") {
    (void)params_from_json(baseline_registry(), parameters, BaselineParams{}, kind);
  } else if (kind == "deliberative") {
    (void)params_from_json(deliberative_registry(), parameters, DeliberativeParams{}, kind);
  } else {
    (void)make_logic(kind, parameters);
  }
}

nlohmann::json resolve_logic_name(const std::string& name) {
  validate_logic_name(name);
  if (name == "none") return {{"kind", "none"}, {"parameters", nlohmann::json::object()}};
  if (looks_like_deliberative_name(name))
    return {{"kind", "deliberative"}, {"parameters", deliberative_registry().to_json(DeliberativeParams::from_name(name))}};
  return {{"kind", "baseline"}, {"parameters", baseline_registry().to_json(BaselineParams::from_name(name))}};
}

void validate_logic_name(const std::string& name, const LogicDefaults& defaults) {
  check_logic_name_length(name);
  if (name == "none") return;
  if (looks_like_deliberative_name(name)) {
    (void)DeliberativeParams::from_name(name, defaults.deliberative);
    return;
  }
  if (looks_like_baseline_name(name)) {
    if (!matches_baseline_name_form(name)) refuse_name(name);
    (void)BaselineParams::from_name(name, defaults.baseline);
    return;
  }
  refuse_name(name);
}

}  // namespace cafarm
