#include "sim/job.hpp"

#include "core/json_integer.hpp"

#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace cafarm {

const char* outcome_name(Outcome outcome) {
  switch (outcome) {
    case Outcome::cr: return "CR";
    case Outcome::cd: return "CD";
    case Outcome::fa: return "FA";
    case Outcome::md: return "MD";
    case Outcome::in: return "IN";
    case Outcome::la: return "LA";
  }
  return "?";
}

Outcome classify_outcome(bool necessary_alert, bool alert, bool nmac) {
  if (!alert) return nmac ? Outcome::md : Outcome::cr;
  if (necessary_alert) return nmac ? Outcome::la : Outcome::cd;
  return nmac ? Outcome::in : Outcome::fa;
}

Outcome outcome_from_name(const std::string& name) {
  for (Outcome o : {Outcome::cr, Outcome::cd, Outcome::fa, Outcome::md, Outcome::in, Outcome::la})
    if (name == outcome_name(o)) return o;
  throw std::invalid_argument("outcome '" + name + "': allowed CR, CD, FA, MD, IN, LA");
}

const params::Registry<ConditionSpec>& condition_registry() {
  using namespace params;
  static const Registry<ConditionSpec> r = [] {
    Registry<ConditionSpec> g;
    g.boolean("field_of_regard", "field_of_regard", [](auto& c) -> auto& { return c.field_of_regard; },
              "FOR switch: the intruder is seen only inside the field of regard", "eq. 3.5.12, Table 4.3")
        .boolean("noise", "noise", [](auto& c) -> auto& { return c.noise; },
                 "tracker error switch (default: noise_level > 0)", "eq. 3.5.13, Table 4.3")
        .number("noise_level", "noise_level", [](auto& c) -> auto& { return c.noise_level; },
                {.lo = 0, .hi = 100, .doc = "kappa: the tracker error level", .ref = "eq. 3.5.13, Table 4.3"})
        .boolean("roll_stabilised_for", "roll_stabilised_for", [](auto& c) -> auto& { return c.roll_stabilised_for; },
                 "FOR fixed to the roll-stabilised frame instead of the body", "§3.5.2")
        .boolean("intruder_disturbance", "intruder_disturbance", [](auto& c) -> auto& { return c.intruder_disturbance; },
                 "intruder command disturbance switch", "eq. 3.3.1-3.3.2");
    return g;
  }();
  return r;
}

SurveillanceParams ConditionSpec::surveillance_params() const {
  SurveillanceParams p = surveillance;
  p.field_of_regard_enabled = field_of_regard;
  p.noise_enabled = noise;
  p.noise_level = noise_level;
  p.for_frame = roll_stabilised_for ? ForFrame::roll_stabilised : ForFrame::body_fixed;
  return p;
}

IntruderParams ConditionSpec::intruder_params() const {
  IntruderParams p = intruder;
  p.command_disturbance = intruder_disturbance;
  return p;
}

nlohmann::json ConditionSpec::resolved_parameters() const {
  return {{"surveillance", surveillance_registry().to_json(surveillance_params())},
          {"intruder", intruder_registry().to_json(intruder_params())}};
}

namespace {
// The model parameters of a condition, written only when they differ from
// the defaults: the JSON of a condition without them (every shipped sweep's)
// is what it was before conditions had them.
const nlohmann::json& default_surveillance_json() {
  static const nlohmann::json j = surveillance_registry().to_json(SurveillanceParams{});
  return j;
}
const nlohmann::json& default_intruder_json() {
  static const nlohmann::json j = intruder_registry().to_json(IntruderParams{});
  return j;
}
}  // namespace

void to_json(nlohmann::json& j, const ConditionSpec& c) {
  j = condition_registry().to_json(c);
  j["name"] = c.name;
  nlohmann::json surveillance = surveillance_registry().to_json(c.surveillance);
  if (surveillance != default_surveillance_json()) j["surveillance"] = std::move(surveillance);
  nlohmann::json intruder = intruder_registry().to_json(c.intruder);
  if (intruder != default_intruder_json()) j["intruder"] = std::move(intruder);
}

void from_json(const nlohmann::json& j, ConditionSpec& c) {
  c = ConditionSpec{};
  c.name = j.at("name").get<std::string>();
  for (const auto& f : condition_registry().fields())
    if (!j.contains(f.member)) throw std::invalid_argument("condition: missing '" + f.member + "'");
  nlohmann::json switches = j;
  switches.erase("name");
  switches.erase("surveillance");
  switches.erase("intruder");
  condition_registry().from_json(switches, c, "condition");
  if (j.contains("surveillance")) surveillance_registry().from_json(j.at("surveillance"), c.surveillance, "condition.surveillance");
  if (j.contains("intruder")) intruder_registry().from_json(j.at("intruder"), c.intruder, "condition.intruder");
}

void to_json(nlohmann::json& j, const PluginSpec& p) {
  // The parameters as the object they are; parameters_json is its canonical dump, so this reads back equal.
  nlohmann::json parameters = nlohmann::json::parse(p.parameters_json, nullptr, false);
  j = nlohmann::json{{"path", p.path}, {"sha256", p.sha256}, {"parameters", std::move(parameters)}};
}

void from_json(const nlohmann::json& j, PluginSpec& p) {
  p.path = j.at("path").get<std::string>();
  p.sha256 = j.at("sha256").get<std::string>();
  const nlohmann::json& parameters = j.at("parameters");
  if (!parameters.is_object()) throw std::invalid_argument("plugin.parameters: must be a JSON object");
  p.parameters_json = parameters.dump();
}

void to_json(nlohmann::json& j, const JobSpec& s) {
  j = nlohmann::json{{"campaign_seed", s.campaign_seed},
                     {"encounter_index", s.encounter_index},
                     {"condition", s.condition},
                     {"logic", s.logic},
                     {"step_s", s.step_s}};
  // Only plug-in jobs carry the key, and only [[logics]] tables the kind: every other
  // spec keeps its text (and the stores their job tables).
  if (s.plugin) j["plugin"] = *s.plugin;
  if (!s.logic_kind.empty()) {
    j["logic_kind"] = s.logic_kind;
    j["logic_parameters"] = s.logic_parameters;
  }
}

void from_json(const nlohmann::json& j, JobSpec& s) {
  s.campaign_seed = json_integer<std::uint64_t>(j, "campaign_seed");
  s.encounter_index = json_integer<std::uint64_t>(j, "encounter_index");
  s.condition = j.at("condition").get<ConditionSpec>();
  s.logic = j.at("logic").get<std::string>();
  s.step_s = j.at("step_s").get<double>();
  s.plugin.reset();
  if (const auto it = j.find("plugin"); it != j.end()) s.plugin = it->get<PluginSpec>();
  s.logic_kind.clear();
  s.logic_parameters = nlohmann::json();
  if (j.contains("logic_kind")) {
    s.logic_kind = j.at("logic_kind").get<std::string>();
    s.logic_parameters = j.at("logic_parameters");
  }
  if (s.plugin && !s.logic_kind.empty()) throw std::invalid_argument("job spec: a plug-in job has no logic_kind");
}

void to_json(nlohmann::json& j, const JobResult& r) {
  j = nlohmann::json::object();
  for_each_result_field(r, [&](const char* name, const auto& value) {
    if constexpr (std::is_same_v<std::decay_t<decltype(value)>, Outcome>)
      j[name] = outcome_name(value);
    else
      j[name] = value;
  });
}

bool result_field_describes_alert(std::string_view name) {
  static constexpr std::array<std::string_view, 7> kAlertFields = {
      "clear_of_conflict",  "feedback_availability", "feedback_error",       "first_alert_s",
      "first_alert_tcpa_s", "first_alert_range_h_m", "first_alert_range_v_m"};
  for (const std::string_view field : kAlertFields)
    if (field == name) return true;
  return false;
}

bool result_field_has_value(const JobResult& r, std::string_view name) {
  bool has_value = true;
  for_each_result_value(r, [&](const char* field, const auto&, bool has) {
    if (field == name) has_value = has;
  });
  return has_value;
}

nlohmann::json result_output_json(const JobResult& r) {
  nlohmann::json j = r;
  for_each_result_value(r, [&](const char* name, const auto&, bool has_value) {
    if (!has_value) j[name] = nullptr;
  });
  return j;
}

void from_json(const nlohmann::json& j, JobResult& r) {
  static const JobResult defaults;
  const bool alert = j.at("alert").get<bool>();
  for_each_result_field(r, defaults, [&](const char* name, auto& value, const auto& fallback) {
    using T = std::decay_t<decltype(value)>;
    // A field without a value (result_output_json): JobResult's default.
    if (!alert && result_field_describes_alert(name) && j.at(name).is_null())
      value = fallback;
    else if constexpr (std::is_same_v<T, Outcome>)
      value = outcome_from_name(j.at(name).get<std::string>());
    else if constexpr (std::is_same_v<T, int>)
      value = json_integer<int>(j, name);
    else
      value = j.at(name).get<T>();
  });
}

std::vector<std::string> plugin_spec_problems(const PluginSpec& p) {
  std::vector<std::string> out;
  if (p.path.empty() || p.path.front() != '/' || p.path.size() > kMaxPluginPathLength)
    out.push_back("plugin.path \"" + p.path.substr(0, 80) + "\": allowed an absolute path of at most " +
                  std::to_string(kMaxPluginPathLength) + " characters");
  bool hex = p.sha256.size() == 64;
  for (char c : p.sha256) hex = hex && ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'));
  if (!hex) out.push_back("plugin.sha256 \"" + p.sha256.substr(0, 80) + "\": allowed 64 lowercase hex digits");
  if (p.parameters_json.size() > kMaxPluginParametersLength) {
    out.push_back("plugin.parameters: " + std::to_string(p.parameters_json.size()) + " characters of JSON, allowed at most " +
                  std::to_string(kMaxPluginParametersLength));
  } else {
    const nlohmann::json parameters = nlohmann::json::parse(p.parameters_json, nullptr, false);
    if (!parameters.is_object() || parameters.dump() != p.parameters_json)
      out.push_back("plugin.parameters: must be a JSON object in canonical form (compact, sorted keys)");
  }
  return out;
}

std::vector<std::string> result_problems(const JobResult& r) {
  std::vector<std::string> out;
  auto finite_nonnegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (r.outcome != classify_outcome(r.nmac_unequipped, r.alert, r.nmac))
    out.push_back(std::string("outcome ") + outcome_name(r.outcome) + " disagrees with its flags (Table 4.1: " +
                  outcome_name(classify_outcome(r.nmac_unequipped, r.alert, r.nmac)) + ")");
  if (r.conflicts < 0) out.push_back("conflicts = " + std::to_string(r.conflicts) + ": allowed >= 0");
  if (r.alert && r.conflicts < 1) out.push_back("an alert with no conflict");
  if (!r.alert && r.conflicts != 0) out.push_back("conflicts without an alert");
  if (!(std::isfinite(r.feedback_availability) && r.feedback_availability >= 0.0 && r.feedback_availability <= 1.0))
    out.push_back("feedback_availability = " + std::to_string(r.feedback_availability) + ": allowed [0, 1]");
  if (!finite_nonnegative(r.feedback_error))
    out.push_back("feedback_error = " + std::to_string(r.feedback_error) + ": allowed finite >= 0");
  for (const auto& [value, name] : {std::pair{r.min_horizontal_m, "min_horizontal_m"}, {r.min_vertical_m, "min_vertical_m"},
                                    {r.min_horizontal_unequipped_m, "min_horizontal_unequipped_m"},
                                    {r.min_vertical_unequipped_m, "min_vertical_unequipped_m"}}) {
    if (!finite_nonnegative(value)) out.push_back(std::string(name) + " = " + std::to_string(value) + ": allowed finite >= 0");
  }
  if (r.alert ? !finite_nonnegative(r.first_alert_s) : r.first_alert_s != -1.0)
    out.push_back("first_alert_s = " + std::to_string(r.first_alert_s) + ": disagrees with the alert flag");
  for (const double v : {r.first_alert_tcpa_s, r.first_alert_range_h_m, r.first_alert_range_v_m})
    if (!std::isfinite(v)) out.push_back("a first-alert geometry value is not finite");
  return out;
}
}  // namespace cafarm
