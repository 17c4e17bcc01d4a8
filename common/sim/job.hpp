#pragma once
// One job of a campaign: one (encounter, surveillance condition, logic) triple.
// This is the unit the farm distributes and the unit `cafarm simulate` runs in
// process: both call run_job() below, so a result never depends on where it ran.
//
// A JobSpec is fully resolved (no defaults left to the runner) and is stored
// with its result; JSON is its wire and storage format.
#include <bit>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "intruder/intruder.hpp"
#include "surveillance/surveillance.hpp"

namespace cafarm {

// A surveillance condition (thesis Table 4.3, Figure 3.14).
struct ConditionSpec {
  std::string name = "cooperative-0";
  bool field_of_regard = false;       // FOR switch: limited field of regard (eq. 3.5.12)
  bool noise = false;                 // tracker error switch (eq. 3.5.13)
  double noise_level = 0.0;           // kappa, the tracker error level [-]
  bool roll_stabilised_for = false;   // FOR fixed to the roll-stabilised frame instead of the body
  bool intruder_disturbance = false;  // intruder command disturbance switch (eq. 3.3.1-3.3.2)
  // The models' other parameters (a [[conditions]] table's surveillance.* and
  // intruder.* keys). The switches above override the surveillance ones of
  // the same meaning; intruder.command_disturbance is intruder_disturbance.
  SurveillanceParams surveillance;
  IntruderParams intruder;
  bool operator==(const ConditionSpec&) const = default;

  // What the models are built with (run_job): the parameters with the switches applied.
  SurveillanceParams surveillance_params() const;
  IntruderParams intruder_params() const;
  // Those two as {"surveillance": {...}, "intruder": {...}}, every member (SI):
  // what the store keeps in conditions.parameters_json (schema_v5.sql).
  nlohmann::json resolved_parameters() const;
};

// A logic compiled outside cafarm, loaded from a shared object through the
// C ABI of cafarm/logic_plugin.h (docs/plugins.md). The campaign pins the
// build by its SHA-256: a worker whose file differs fails the job, saying so.
struct PluginSpec {
  std::string path;                    // absolute path of the .so, the same on every worker host
  std::string sha256;                  // SHA-256 of the file, 64 lowercase hex digits
  std::string parameters_json = "{}";  // handed to create(): a JSON object, canonical text (sorted keys, compact)
  bool operator==(const PluginSpec&) const = default;
};

// The longest job spec text a worker parses [bytes] (bus::kMaxSpecText, which
// worker.cpp asserts equal); the bounds below keep a plug-in's spec within it.
inline constexpr std::size_t kMaxJobSpecText = 65536;
inline constexpr std::size_t kMaxPluginPathLength = 1024;
inline constexpr std::size_t kMaxPluginParametersLength = 2048;

// The declaration of a condition's switches (the keys of a [[conditions]] table
// beside name, surveillance.* and intruder.*). `noise`, when not given, is noise_level > 0.
const params::Registry<ConditionSpec>& condition_registry();

struct JobSpec {
  std::uint64_t campaign_seed = 1;
  std::uint64_t encounter_index = 0;
  ConditionSpec condition;
  // The logic's label. Without logic_kind and plugin it is a shorthand name,
  // which alone determines the logic: "none", "CAS-<t s>-<d ft>[@<rate>Hz]", ...
  // (logic_factory.hpp); job specs of shorthands are what they were before
  // [[logics]] tables existed. With logic_kind (a [[logics]] table that is not
  // a shorthand), logic_parameters carries the kind's resolved parameters
  // (logic_factory.hpp make_logic), so a worker needs nothing else. With
  // plugin, it is the label the sweep gives the plug-in logic.
  std::string logic = "none";
  std::string logic_kind;
  nlohmann::json logic_parameters;
  double step_s = 0.1;               // simulation step [s]
  std::optional<PluginSpec> plugin;  // set for a plug-in logic; absent from the JSON otherwise
  bool logic_is_none() const { return !plugin && (logic_kind.empty() ? logic == "none" : logic_kind == "none"); }
  bool operator==(const JobSpec&) const = default;
};

// The outcome categories of Table 4.1.
enum class Outcome : std::uint8_t { cr, cd, fa, md, in, la };
const char* outcome_name(Outcome outcome);  // "CR", "CD", ...
Outcome outcome_from_name(const std::string& name);  // its inverse; std::invalid_argument for another text

// Table 4.1 from the three basic events: necessary alert (the unequipped run
// has an NMAC), alert issued, NMAC in the equipped run. Two combinations
// cannot occur while a run without alert flies exactly the unequipped
// trajectory (both runs share every random stream); should they ever occur,
// an NMAC without alert counts as MD and a clean run without alert as CR, so
// that N, NM and A keep the thesis's identities.
Outcome classify_outcome(bool necessary_alert, bool alert, bool nmac);

// The result of one job: the equipped and the unequipped run of the same
// encounter under the same condition, classified (Table 4.1), with the
// per-encounter features of §4.3.1 and the first-alert geometry of §6.3.1.
struct JobResult {
  bool nmac_unequipped = false;  // necessary alert (NA): the original trajectories give an NMAC
  bool nmac = false;             // NMAC in the equipped run
  bool alert = false;            // the logic issued at least one alert
  Outcome outcome = Outcome::cr;
  double min_horizontal_m = 0.0;       // equipped: horizontal separation at the closest approach [m]
  double min_vertical_m = 0.0;         // equipped: vertical separation at that instant [m]
  double min_horizontal_unequipped_m = 0.0;
  double min_vertical_unequipped_m = 0.0;
  int conflicts = 0;                   // N_con
  bool clear_of_conflict = true;       // delta_CoC (meaningful when alert)
  double feedback_availability = 0.0;  // lambda_ava (eq. 4.3.1), when alert
  double feedback_error = 0.0;         // lambda_err (eq. 4.3.2-4.3.4), when alert
  double first_alert_s = -1.0;         // time of the first alert [s], -1 without alert
  double first_alert_tcpa_s = 0.0;     // linear time to CPA at the first alert [s]
  double first_alert_range_h_m = 0.0;  // horizontal range at the first alert [m]
  double first_alert_range_v_m = 0.0;  // vertical range at the first alert [m]
  // Manoeuvring of the original (nominal) trajectories (Table 4.2).
  bool host_turning = false, host_horizontally_accelerating = false, host_vertically_accelerating = false;
  bool intruder_turning = false, intruder_horizontally_accelerating = false,
       intruder_vertically_accelerating = false;
  bool operator==(const JobResult&) const = default;
};

// The one list of JobResult's fields: calls f(name, a.field, b.field) for
// each, in declaration order, where a and b are any two structs with
// JobResult's member names (JobResult itself, the bus's cafarm_bus_JobResult).
// The name is the field's JSON key and its column in the store's results
// table. to_json, from_json, the bus's wire conversion and the store's INSERT
// walk it; canonical_result writes the same fields in its own (sorted) order,
// held to the JSON dump by a test.
template <class A, class B, class F>
void for_each_result_field(A& a, B& b, F&& f) {
  f("nmac_unequipped", a.nmac_unequipped, b.nmac_unequipped);
  f("nmac", a.nmac, b.nmac);
  f("alert", a.alert, b.alert);
  f("outcome", a.outcome, b.outcome);
  f("min_horizontal_m", a.min_horizontal_m, b.min_horizontal_m);
  f("min_vertical_m", a.min_vertical_m, b.min_vertical_m);
  f("min_horizontal_unequipped_m", a.min_horizontal_unequipped_m, b.min_horizontal_unequipped_m);
  f("min_vertical_unequipped_m", a.min_vertical_unequipped_m, b.min_vertical_unequipped_m);
  f("conflicts", a.conflicts, b.conflicts);
  f("clear_of_conflict", a.clear_of_conflict, b.clear_of_conflict);
  f("feedback_availability", a.feedback_availability, b.feedback_availability);
  f("feedback_error", a.feedback_error, b.feedback_error);
  f("first_alert_s", a.first_alert_s, b.first_alert_s);
  f("first_alert_tcpa_s", a.first_alert_tcpa_s, b.first_alert_tcpa_s);
  f("first_alert_range_h_m", a.first_alert_range_h_m, b.first_alert_range_h_m);
  f("first_alert_range_v_m", a.first_alert_range_v_m, b.first_alert_range_v_m);
  f("host_turning", a.host_turning, b.host_turning);
  f("host_horizontally_accelerating", a.host_horizontally_accelerating, b.host_horizontally_accelerating);
  f("host_vertically_accelerating", a.host_vertically_accelerating, b.host_vertically_accelerating);
  f("intruder_turning", a.intruder_turning, b.intruder_turning);
  f("intruder_horizontally_accelerating", a.intruder_horizontally_accelerating, b.intruder_horizontally_accelerating);
  f("intruder_vertically_accelerating", a.intruder_vertically_accelerating, b.intruder_vertically_accelerating);
}
// The same for one result: f(name, r.field).
template <class R, class F>
void for_each_result_field(R& r, F&& f) {
  for_each_result_field(r, r, [&](const char* name, auto& field, auto&) { f(name, field); });
}

// The fields a result has no value for. Those that describe alerts
// (clear_of_conflict, feedback_availability, feedback_error and the
// first_alert_* geometry, §4.3.1 and §6.3.1) have none for a run without an
// alert, while they hold JobResult's defaults (a run that gave another value
// keeps it). JobResult holds the defaults, so the canonical text (the digest,
// evaluation/digest.hpp) writes what it always wrote; the store keeps NULL
// (schema_v9.sql) and gives the default back, and the JSON outputs write null
// (result_output_json; from_json reads null back as the default).
bool result_field_describes_alert(std::string_view name);
bool result_field_has_value(const JobResult& r, std::string_view name);
// Calls f(name, r.field, has_value) for each field, in for_each_result_field's
// order: one walk (the store's INSERT runs it per result).
template <class F>
void for_each_result_value(const JobResult& r, F&& f) {
  static const JobResult defaults;
  for_each_result_field(r, defaults, [&](const char* name, const auto& value, const auto& fallback) {
    using T = std::decay_t<decltype(value)>;
    bool at_default;
    if constexpr (std::is_same_v<T, double>)
      at_default = std::bit_cast<std::uint64_t>(value) == std::bit_cast<std::uint64_t>(fallback);  // -0.0 is not 0.0
    else
      at_default = value == fallback;
    f(name, value, r.alert || !at_default || !result_field_describes_alert(name));
  });
}
// to_json with null for every field that has no value: the result in the
// JSON the commands print and write (`simulate --results`, `trace`).
nlohmann::json result_output_json(const JobResult& r);

// What makes a result impossible (empty: none): an outcome that disagrees with
// its NA / alert / NMAC flags (Table 4.1), conflicts below 0, an alert with no
// conflict or a conflict without alert, feedback availability outside [0, 1],
// a negative or non-finite feedback error or separation, a first-alert time
// that disagrees with the alert flag. The coordinator refuses such results
// from the bus (issue 13); Store::inconsistencies checks the same rules on a
// store's typed columns in SQL.
std::vector<std::string> result_problems(const JobResult& r);

void to_json(nlohmann::json& j, const ConditionSpec& c);
void from_json(const nlohmann::json& j, ConditionSpec& c);
void to_json(nlohmann::json& j, const PluginSpec& p);
void from_json(const nlohmann::json& j, PluginSpec& p);
void to_json(nlohmann::json& j, const JobSpec& s);
void from_json(const nlohmann::json& j, JobSpec& s);
void to_json(nlohmann::json& j, const JobResult& r);
void from_json(const nlohmann::json& j, JobResult& r);

// Checks a spec before it runs; throws std::invalid_argument naming the field
// and the allowed range (e.g. "condition.noise_level = -1: allowed >= 0").
// A plug-in spec is checked for its form (path, hash, parameters) only: its
// file is looked at when the job runs.
void validate(const JobSpec& spec);
// The form checks of a plug-in spec, "plugin.<field>: ..." messages; empty when it is well formed.
std::vector<std::string> plugin_spec_problems(const PluginSpec& plugin);

// Runs one job: generates encounter `encounter_index` of `campaign_seed`,
// simulates it unequipped and equipped under the condition, and classifies it.
// Deterministic: the same spec gives the same result bytes, in any process.
// Throws std::invalid_argument for a bad spec, std::runtime_error for a
// numerical failure; the farm turns both into an error result.
JobResult run_job(const JobSpec& spec);

// The same, also handing out the encounter and the equipped run's time
// history (sim/encounter_run.hpp), for inspecting one decision.
struct JobTrace;
JobResult run_job(const JobSpec& spec, JobTrace* trace);

}  // namespace cafarm
