// run_job: one (encounter, condition, logic) triple, unequipped and equipped.
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "encounter/encounter_model.hpp"
#include "logic/baseline/baseline_logic.hpp"
#include "logic/cpa.hpp"
#include "logic/logic_factory.hpp"
#include "logic/plugin/plugin_logic.hpp"
#include "sim/encounter_run.hpp"
#include "sim/job.hpp"

namespace cafarm {

namespace {

// The encounter model with the default tables, loaded once per process and
// read-only afterwards (safe to share between threads).
const EncounterModel& default_encounter_model() {
  static const EncounterModel model(load_encounter_tables(default_encounter_tables_path()));
  return model;
}

const HostAircraft& default_host() {
  static const HostAircraft host{HostParams{}};
  return host;
}

// What identifies a job's logic (a shorthand name, or a kind and its resolved
// parameters), kept per thread to check and build a logic once, not per job:
// compared as values, so a job costs no serialisation of its parameters.
struct LogicIdentity {
  std::string logic, kind;
  nlohmann::json parameters;
  bool valid = false;
  bool is(const JobSpec& spec) const {
    return valid && spec.logic == logic && spec.logic_kind == kind && spec.logic_parameters == parameters;
  }
  void set(const JobSpec& spec) {
    logic = spec.logic;
    kind = spec.logic_kind;
    parameters = spec.logic_parameters;
    valid = true;
  }
};

}  // namespace

void validate(const JobSpec& spec) {
  std::vector<std::string> errors;
  auto check = [&](bool ok, const std::string& message) {
    if (!ok) errors.push_back(message);
  };
  // Messages are formatted only for a failing check (validate runs per job).
  // 0.1 s / k for k = 1..100: the models' sample interval divided evenly (a
  // finer step costs k times the time and buys nothing the tests can see);
  // "evenly" to a few ulps, so 0.1000000000001 is refused, 0.1 / 3 accepted.
  const double steps_per_sample = std::round(0.1 / spec.step_s);
  if (!(std::isfinite(spec.step_s) && steps_per_sample >= 1.0 && steps_per_sample <= 100.0 &&
        std::abs(spec.step_s - 0.1 / steps_per_sample) <= 4.0 * std::numeric_limits<double>::epsilon() * spec.step_s)) {
    std::ostringstream step;
    step << std::setprecision(17) << spec.step_s;
    errors.push_back("step_s = " + step.str() +
                     ": allowed 0.1 s / k for an integer k in 1..100 (e.g. 0.1, 0.05, 0.02, 0.01, 0.001)");
  }
  for (const auto& e : condition_registry().validate(spec.condition, "condition.")) errors.push_back(e);
  check(!spec.condition.name.empty(), "condition.name: must not be empty");
  for (const auto& e : spec.condition.surveillance_params().validate()) errors.push_back("condition: " + e);
  for (const auto& e : spec.condition.intruder_params().validate()) errors.push_back("condition: " + e);
  // The logic is checked once per thread and logic (its validation builds
  // every message eagerly); a logic that failed is re-checked each time.
  check(spec.logic_kind.empty() || !spec.logic.empty(), "logic: the label must not be empty");
  thread_local LogicIdentity last_valid_logic;
  if (spec.plugin) {
    // A plug-in's label names no built-in logic; its file is checked when it is loaded (fresh_logic).
    try {
      check_logic_name_length(spec.logic);
      if (spec.logic.empty() || spec.logic == "none")
        errors.push_back("logic = \"" + spec.logic + "\": a plug-in's name must not be empty nor \"none\"");
    } catch (const std::invalid_argument& e) {
      errors.push_back(std::string("logic: ") + e.what());
    }
    check(spec.logic_kind.empty(), "logic_kind: a plug-in job has none (its logic is `plugin`)");
    for (const std::string& e : plugin_spec_problems(*spec.plugin)) errors.push_back(e);
  } else if (!last_valid_logic.is(spec)) {
    try {
      if (spec.logic_kind.empty())
        validate_logic_name(spec.logic);
      else
        validate_logic(spec.logic_kind, spec.logic_parameters);
      last_valid_logic.set(spec);
    } catch (const std::invalid_argument& e) {
      errors.push_back(std::string("logic: ") + e.what());
    }
  }
  if (!errors.empty()) {
    std::string message = errors.front();
    for (std::size_t i = 1; i < errors.size(); ++i) message += "; " + errors[i];
    throw std::invalid_argument(message);
  }
}

namespace {

// A fresh logic for `name`: a copy of a per-thread prototype built by
// make_logic (a copy of a never-updated baseline logic is exactly a new one,
// without parsing the name and validating the parameters for every job).
std::unique_ptr<CollisionAvoidanceLogic> build_logic(const JobSpec& spec) {
  return spec.logic_kind.empty() ? make_logic(spec.logic) : make_logic(spec.logic_kind, spec.logic_parameters);
}

std::unique_ptr<CollisionAvoidanceLogic> fresh_logic(const JobSpec& spec) {
  // A plug-in instance is made by its library for every run (its file's hash checked, logic/plugin/).
  if (spec.plugin) return make_plugin_logic(spec.plugin->path, spec.plugin->parameters_json, spec.plugin->sha256);
  thread_local LogicIdentity prototype_identity;
  thread_local std::unique_ptr<CollisionAvoidanceLogic> prototype;
  if (prototype == nullptr || !prototype_identity.is(spec)) {
    prototype.reset();
    prototype = build_logic(spec);
    prototype_identity.set(spec);
  }
  if (const auto* baseline = dynamic_cast<const BaselineLogic*>(prototype.get()))
    return std::make_unique<BaselineLogic>(*baseline);
  return build_logic(spec);
}

}  // namespace

JobResult run_job(const JobSpec& spec) { return run_job(spec, nullptr); }

JobResult run_job(const JobSpec& spec, JobTrace* trace) {
  validate(spec);
  // Per-thread buffers reused from job to job (no allocation per encounter);
  // generate_into overwrites every field.
  thread_local Encounter encounter_buffer;
  thread_local NominalCommandCache commands;
  default_encounter_model().generate_into(spec.campaign_seed, spec.encounter_index, encounter_buffer);
  const Encounter& encounter = encounter_buffer;
  commands.filled = false;  // a new encounter
  const IntruderModel intruder(spec.condition.intruder_params());
  const RunModels unequipped_models{default_host(), intruder, nullptr};

  // Random streams of this job (core/random.hpp): keyed by the encounter and
  // the condition's name, so every logic meets the same noise sequence.
  const std::uint64_t condition_key = stable_hash(spec.condition.name);
  auto disturbance_stream = [&] {
    return RandomStream(spec.campaign_seed, spec.encounter_index, streams::intruder_disturbance, condition_key);
  };

  JobResult result;
  RandomStream disturbance_unequipped = disturbance_stream();
  RunTrace unequipped_trace, equipped_trace;
  const RunSummary unequipped = run_encounter(
      encounter, unequipped_models, nullptr,
      RunStreams{nullptr, spec.condition.intruder_disturbance ? &disturbance_unequipped : nullptr}, spec.step_s,
      trace != nullptr ? &unequipped_trace : nullptr, !spec.logic_is_none() ? &commands : nullptr);
  result.nmac_unequipped = unequipped.nmac;
  result.min_horizontal_unequipped_m = unequipped.min_horizontal_m;
  result.min_vertical_unequipped_m = unequipped.min_vertical_m;

  RunSummary equipped = unequipped;
  // Without a logic the equipped run is the unequipped run.
  if (!spec.logic_is_none()) {
    std::unique_ptr<CollisionAvoidanceLogic> logic = fresh_logic(spec);
    const SurveillanceModel surveillance(spec.condition.surveillance_params());
    RandomStream noise(spec.campaign_seed, spec.encounter_index, streams::surveillance, condition_key);
    RandomStream disturbance_equipped = disturbance_stream();
    equipped = run_encounter(encounter, RunModels{default_host(), intruder, &surveillance}, logic.get(),
                             RunStreams{&noise, spec.condition.intruder_disturbance ? &disturbance_equipped : nullptr},
                             spec.step_s, trace != nullptr ? &equipped_trace : nullptr, &commands);
  } else {
    equipped_trace = unequipped_trace;
  }
  if (trace != nullptr) {
    trace->encounter = encounter;
    trace->unequipped = std::move(unequipped_trace.steps);
    trace->equipped = std::move(equipped_trace.steps);
    trace->plans = std::move(equipped_trace.plans);
  }
  result.nmac = equipped.nmac;
  result.alert = equipped.alert;
  result.outcome = classify_outcome(result.nmac_unequipped, result.alert, result.nmac);
  result.min_horizontal_m = equipped.min_horizontal_m;
  result.min_vertical_m = equipped.min_vertical_m;
  result.conflicts = equipped.conflicts;
  result.clear_of_conflict = equipped.clear_of_conflict;
  result.feedback_availability = equipped.feedback_availability;
  result.feedback_error = equipped.feedback_error;
  if (equipped.alert) {
    // Geometry at the first alert, from the true states (§6.3.1).
    const CpaGeometry g = cpa_geometry(equipped.host_at_first_alert.position_m, equipped.host_at_first_alert.velocity_mps,
                                       equipped.intruder_at_first_alert.position_m,
                                       equipped.intruder_at_first_alert.velocity_mps);
    result.first_alert_s = equipped.first_alert_s;
    result.first_alert_tcpa_s = g.time_to_cpa_s;
    result.first_alert_range_h_m = g.horizontal_range_m;
    result.first_alert_range_v_m = g.vertical_range_m;
  }

  const ManoeuvreFlags host_flags = classify_manoeuvres(encounter.host_nominal);
  const ManoeuvreFlags intruder_flags = classify_manoeuvres(encounter.intruder_nominal);
  result.host_turning = host_flags.turning;
  result.host_horizontally_accelerating = host_flags.horizontally_accelerating;
  result.host_vertically_accelerating = host_flags.vertically_accelerating;
  result.intruder_turning = intruder_flags.turning;
  result.intruder_horizontally_accelerating = intruder_flags.horizontally_accelerating;
  result.intruder_vertically_accelerating = intruder_flags.vertically_accelerating;
  // A plug-in's outputs are checked per update (PluginLogic); what they add up
  // to is checked here, so the coordinator never refuses (and re-issues for
  // ever) an impossible result: the job fails with the reason instead.
  if (spec.plugin)
    if (const std::vector<std::string> problems = result_problems(result); !problems.empty())
      throw std::runtime_error("plug-in logic '" + spec.logic + "' (" + spec.plugin->path +
                               ") gave an impossible result: " + problems.front());
  // No negative zero (x + 0.0 is x for every other double): the store keeps
  // results in REAL columns, which give -0.0 back as 0.0, and makes the
  // canonical text the digest hashes from them (schema_v8.sql).
  for_each_result_field(result, [](const char*, auto& value) {
    if constexpr (std::is_same_v<std::decay_t<decltype(value)>, double>) value += 0.0;
  });
  return result;
}

}  // namespace cafarm
