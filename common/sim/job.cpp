#include "sim/job.hpp"

#include "core/json_integer.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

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

namespace {
Outcome outcome_from_name(const std::string& name) {
  for (Outcome o : {Outcome::cr, Outcome::cd, Outcome::fa, Outcome::md, Outcome::in, Outcome::la})
    if (name == outcome_name(o)) return o;
  throw std::invalid_argument("outcome '" + name + "': allowed CR, CD, FA, MD, IN, LA");
}
}  // namespace

void to_json(nlohmann::json& j, const ConditionSpec& c) {
  j = nlohmann::json{{"name", c.name},
                     {"field_of_regard", c.field_of_regard},
                     {"noise", c.noise},
                     {"noise_level", c.noise_level},
                     {"roll_stabilised_for", c.roll_stabilised_for},
                     {"intruder_disturbance", c.intruder_disturbance}};
}

void from_json(const nlohmann::json& j, ConditionSpec& c) {
  c.name = j.at("name").get<std::string>();
  c.field_of_regard = j.at("field_of_regard").get<bool>();
  c.noise = j.at("noise").get<bool>();
  c.noise_level = j.at("noise_level").get<double>();
  c.roll_stabilised_for = j.at("roll_stabilised_for").get<bool>();
  c.intruder_disturbance = j.at("intruder_disturbance").get<bool>();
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
  // Only plug-in jobs carry the key: every other spec keeps its text (and the stores their job tables).
  if (s.plugin) j["plugin"] = *s.plugin;
}

void from_json(const nlohmann::json& j, JobSpec& s) {
  s.campaign_seed = json_integer<std::uint64_t>(j, "campaign_seed");
  s.encounter_index = json_integer<std::uint64_t>(j, "encounter_index");
  s.condition = j.at("condition").get<ConditionSpec>();
  s.logic = j.at("logic").get<std::string>();
  s.step_s = j.at("step_s").get<double>();
  s.plugin.reset();
  if (const auto it = j.find("plugin"); it != j.end()) s.plugin = it->get<PluginSpec>();
}

void to_json(nlohmann::json& j, const JobResult& r) {
  j = nlohmann::json{
      {"nmac_unequipped", r.nmac_unequipped},
      {"nmac", r.nmac},
      {"alert", r.alert},
      {"outcome", outcome_name(r.outcome)},
      {"min_horizontal_m", r.min_horizontal_m},
      {"min_vertical_m", r.min_vertical_m},
      {"min_horizontal_unequipped_m", r.min_horizontal_unequipped_m},
      {"min_vertical_unequipped_m", r.min_vertical_unequipped_m},
      {"conflicts", r.conflicts},
      {"clear_of_conflict", r.clear_of_conflict},
      {"feedback_availability", r.feedback_availability},
      {"feedback_error", r.feedback_error},
      {"first_alert_s", r.first_alert_s},
      {"first_alert_tcpa_s", r.first_alert_tcpa_s},
      {"first_alert_range_h_m", r.first_alert_range_h_m},
      {"first_alert_range_v_m", r.first_alert_range_v_m},
      {"host_turning", r.host_turning},
      {"host_horizontally_accelerating", r.host_horizontally_accelerating},
      {"host_vertically_accelerating", r.host_vertically_accelerating},
      {"intruder_turning", r.intruder_turning},
      {"intruder_horizontally_accelerating", r.intruder_horizontally_accelerating},
      {"intruder_vertically_accelerating", r.intruder_vertically_accelerating},
  };
}

void from_json(const nlohmann::json& j, JobResult& r) {
  r.nmac_unequipped = j.at("nmac_unequipped").get<bool>();
  r.nmac = j.at("nmac").get<bool>();
  r.alert = j.at("alert").get<bool>();
  r.outcome = outcome_from_name(j.at("outcome").get<std::string>());
  r.min_horizontal_m = j.at("min_horizontal_m").get<double>();
  r.min_vertical_m = j.at("min_vertical_m").get<double>();
  r.min_horizontal_unequipped_m = j.at("min_horizontal_unequipped_m").get<double>();
  r.min_vertical_unequipped_m = j.at("min_vertical_unequipped_m").get<double>();
  r.conflicts = json_integer<int>(j, "conflicts");
  r.clear_of_conflict = j.at("clear_of_conflict").get<bool>();
  r.feedback_availability = j.at("feedback_availability").get<double>();
  r.feedback_error = j.at("feedback_error").get<double>();
  r.first_alert_s = j.at("first_alert_s").get<double>();
  r.first_alert_tcpa_s = j.at("first_alert_tcpa_s").get<double>();
  r.first_alert_range_h_m = j.at("first_alert_range_h_m").get<double>();
  r.first_alert_range_v_m = j.at("first_alert_range_v_m").get<double>();
  r.host_turning = j.at("host_turning").get<bool>();
  r.host_horizontally_accelerating = j.at("host_horizontally_accelerating").get<bool>();
  r.host_vertically_accelerating = j.at("host_vertically_accelerating").get<bool>();
  r.intruder_turning = j.at("intruder_turning").get<bool>();
  r.intruder_horizontally_accelerating = j.at("intruder_horizontally_accelerating").get<bool>();
  r.intruder_vertically_accelerating = j.at("intruder_vertically_accelerating").get<bool>();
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
