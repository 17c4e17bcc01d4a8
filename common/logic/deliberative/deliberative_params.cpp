#include "logic/deliberative/deliberative_params.hpp"

#include "core/validation.hpp"
#include "logic/logic.hpp"  // check_logic_name_length

#include "planner/solver.hpp"

#include <algorithm>
#include <cmath>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace cafarm {

namespace {

constexpr const char* kNameForm =
    "expected \"CAS-<time threshold s>-<distance threshold ft>-TP\" (the thesis's logic) or \"...-TPX\" (the "
    "improved logic), optionally \"-TP+<ingredient>...\" or \"-TPX~<ingredient>...\" with ingredients of "
    "volume, reactive, hysteresis, dense, envelope, fallback, accel, and the extras \"+detect10\" (detection at 10 Hz), "
    "\"+blind\" (track-loss-aware clearance), \"+pathrate\" (the host's flight-path rate in the planner) and "
    "\"+between\" (the planner's obstacle constraint between collocation points) on either, "
    "then an optional \"@<planning rate>Hz\", numbers > 0 "
    "(e.g. CAS-30-500-TP, CAS-30-500-TPX@2Hz, CAS-30-500-TP+volume, CAS-30-500-TPX~reactive, CAS-30-500-TPX+detect10)";

// The extras: added with + to TP or TPX, never ingredients of TPX.
struct Extra {
  const char* name;
  bool Improvements::*flag;
};
constexpr Extra kExtras[] = {{"detect10", &Improvements::fast_detection},
                             {"blind", &Improvements::track_loss_clearance},
                             {"pathrate", &Improvements::planner_flight_path_rate},
                             {"between", &Improvements::planner_between_points}};

// The ingredient flags in ingredient_names() order.

std::vector<bool*> ingredient_flags(Improvements& i) {
  return {&i.error_budget_volume, &i.reactive_candidate, &i.sense_hysteresis,
          &i.dense_check,         &i.host_envelope,      &i.fallback,
          &i.intruder_acceleration};
}


// One PID loop's five fields; `gain_unit` etc. in the loop's own units (Table 6.1).
params::Registry<PidGains> pid_registry(params::Unit kp_unit, params::Unit ki_unit, params::Unit kd_unit,
                                        params::Unit out_unit, const char* ref) {
  using namespace params;
  Registry<PidGains> g;
  auto suffix = [](Unit u) { return std::string(u.suffix); };
  g.number("kp" + suffix(kp_unit), "kp", [](auto& p) -> auto& { return p.kp; },
           {.unit = kp_unit, .lo = 0, .hi = 1e6, .doc = "proportional gain", .ref = ref})
      .number("ki" + suffix(ki_unit), "ki", [](auto& p) -> auto& { return p.ki; },
              {.unit = ki_unit, .lo = 0, .hi = 1e6, .doc = "integral gain", .ref = ref})
      .number("kd" + suffix(kd_unit), "kd", [](auto& p) -> auto& { return p.kd; },
              {.unit = kd_unit, .lo = 0, .hi = 1e6, .doc = "derivative gain", .ref = ref})
      .number("upper" + suffix(out_unit), "upper", [](auto& p) -> auto& { return p.upper; },
              {.unit = out_unit, .lo = 0, .hi = 1e6, .doc = "output saturation, upper (> lower)", .ref = ref})
      .number("lower" + suffix(out_unit), "lower", [](auto& p) -> auto& { return p.lower; },
              {.unit = out_unit, .lo = -1e6, .hi = 0, .doc = "output saturation, lower", .ref = ref});
  return g;
}

}  // namespace

const params::Registry<DeliberativeParams>& deliberative_registry() {
  using namespace params;
  static const Registry<DeliberativeParams> r = [] {
    Registry<DeliberativeParams> g;
    auto num = [&g](const std::string& key, const std::string& member, auto access, Decl d) {
      g.number(key, member, access, d);
    };
    auto flag = [&g](const std::string& key, const std::string& member, auto access, const char* doc, const char* ref) {
      g.boolean(key, member, access, doc, ref);
    };
    g.mount("", "baseline.", baseline_registry(), [](auto& p) -> auto& { return p.baseline; });
    g.text_choice("solver", "solver", [](auto& p) -> auto& { return p.solver; }, planner::solver_names(),
                  "the planner's solver (never ipopt concurrently; docs/planner.md)", "§5.4, docs/planner.md");
    g.integer("planner_max_evaluations", "planner_max_evaluations",
              [](auto& p) -> auto& { return p.planner_max_evaluations; },
              {.lo = 1, .hi = 1000000, .doc = "planner budget in problem evaluations (deterministic)", .ref = "docs/planner.md"});
    num("trajectory_sample_s", "trajectory_sample_s", [](auto& p) -> auto& { return p.trajectory_sample_s; },
        {.unit = unit::s, .lo = 0, .hi = 1, .lo_open = true, .doc = "sample interval of a planned trajectory kept for the tracker",
         .ref = "§6.2.2"});
    flag("condition_projected_state", "condition_projected_state", [](auto& p) -> auto& { return p.condition_projected_state; },
         "bring the projected host velocity inside the planner's limits before planning (open)", "§5.5.1");
    g.mount("planner.", "planner.", planner::planner_registry(), [](auto& p) -> auto& { return p.planner; });
    num("tracker.rate_hz", "tracker.rate_hz", [](auto& p) -> auto& { return p.tracker.rate_hz; },
        {.unit = unit::hz, .lo = 0, .hi = 1000, .lo_open = true,
         .doc = "tracker rate (the planning period must be a whole multiple of its period)", .ref = "§6.2.3"});
    static const Registry<PidGains> along =
        pid_registry(unit::per_s, unit::none, unit::none, unit::mps, "Table 6.1 (e_x -> V_H,fb)");
    static const Registry<PidGains> cross =
        pid_registry(unit::deg_per_m, unit::deg_per_m_s, unit::deg_s_per_m, unit::deg, "Table 6.1 (e_y -> chi_fb)");
    static const Registry<PidGains> vertical =
        pid_registry(unit::per_s, unit::none, unit::none, unit::mps, "Table 6.1 (e_z -> V_V,fb)");
    g.mount("tracker.along.", "tracker.along.", along, [](auto& p) -> auto& { return p.tracker.along; });
    g.mount("tracker.cross.", "tracker.cross.", cross, [](auto& p) -> auto& { return p.tracker.cross; });
    g.mount("tracker.vertical.", "tracker.vertical.", vertical, [](auto& p) -> auto& { return p.tracker.vertical; });
    g.choice("tracker.anti_windup", "tracker.anti_windup", [](auto& p) -> auto& { return p.tracker.anti_windup; },
             {"clamping", "back_calculation"}, "anti-windup of the PID integrators (open)", "Figure 6.8");
    num("tracker.back_calculation_gain_per_s", "tracker.back_calculation_gain",
        [](auto& p) -> auto& { return p.tracker.back_calculation_gain; },
        {.unit = unit::per_s, .lo = 0, .hi = 1e6, .doc = "K_b, with anti_windup = back_calculation", .ref = "Figure 6.8"});
    num("tracker.vertical_speed_limit_ft_min", "tracker.vertical_speed_limit_mps",
        [](auto& p) -> auto& { return p.tracker.vertical_speed_limit_mps; },
        {.unit = unit::ft_min, .lo = 0, .hi = 1e5, .lo_open = true, .doc = "the host's vertical-speed envelope the command is limited to",
         .ref = "Table 3.7"});
    num("weights.direct_collision", "weights.direct_collision", [](auto& p) -> auto& { return p.weights.direct_collision; },
        {.lo = 0, .hi = 1e6, .doc = "Plan Selector weight of the direct collision risk (open)", .ref = "§6.2.2, Figure 6.5"});
    num("weights.trajectory_collision", "weights.trajectory_collision",
        [](auto& p) -> auto& { return p.weights.trajectory_collision; },
        {.lo = 0, .hi = 1e6, .doc = "weight of the largest obstacle violation (open)", .ref = "§6.2.2"});
    num("weights.flyability", "weights.flyability", [](auto& p) -> auto& { return p.weights.flyability; },
        {.lo = 0, .hi = 1e6, .doc = "weight of the largest performance violation (open)", .ref = "§6.2.2"});
    num("weights.deviation", "weights.deviation", [](auto& p) -> auto& { return p.weights.deviation; },
        {.lo = 0, .hi = 1e6, .doc = "weight of the deviation risk (open)", .ref = "§6.2.2"});
    num("weights.trajectory_collision_scale_pct", "weights.trajectory_collision_scale_pct",
        [](auto& p) -> auto& { return p.weights.trajectory_collision_scale_pct; },
        {.unit = unit::pct, .lo = 0, .hi = 1e6, .lo_open = true, .doc = "normalisation of the obstacle violation", .ref = "§6.2.2"});
    num("weights.flyability_scale_pct", "weights.flyability_scale_pct",
        [](auto& p) -> auto& { return p.weights.flyability_scale_pct; },
        {.unit = unit::pct, .lo = 0, .hi = 1e6, .lo_open = true, .doc = "normalisation of the performance violation", .ref = "§6.2.2"});
    num("weights.deviation_scale_ft", "weights.deviation_scale_m", [](auto& p) -> auto& { return p.weights.deviation_scale_m; },
        {.unit = unit::ft, .lo = 0, .hi = 1e7, .lo_open = true, .doc = "normalisation of the deviation risk", .ref = "§6.2.2"});
    num("weights.violation_dead_zone_pct", "weights.violation_dead_zone_pct",
        [](auto& p) -> auto& { return p.weights.violation_dead_zone_pct; },
        {.unit = unit::pct, .lo = 0, .hi = 1e6, .doc = "violations up to this count as zero", .ref = "Table 5.3"});
    g.choice("initial_plan", "initial_plan", [](auto& p) -> auto& { return p.initial_plan; },
             {"straight_line", "baseline_resolution"},
             "what the host flies before the first resolution trajectory (docs/deliberative.md)", "Figure 6.5, §3.6.2");
    // The ingredients, by their shorthand names (DeliberativeParams::from_name).
    flag("improvements.volume", "improvements.error_budget_volume",
         [](auto& p) -> auto& { return p.improvements.error_budget_volume; },
         "protected volume sized for the error budget, growing from the conflict's opening", "§5.2.2, docs/deliberative.md");
    flag("improvements.reactive", "improvements.reactive_candidate",
         [](auto& p) -> auto& { return p.improvements.reactive_candidate; },
         "the baseline's resolution as one more candidate plan", "§3.6.2, docs/deliberative.md");
    flag("improvements.hysteresis", "improvements.sense_hysteresis",
         [](auto& p) -> auto& { return p.improvements.sense_hysteresis; },
         "keep the side the selected plan passes the intruder on", "docs/deliberative.md");
    flag("improvements.dense", "improvements.dense_check", [](auto& p) -> auto& { return p.improvements.dense_check; },
         "the Plan Assessor checks the volume every 0.1 s", "docs/deliberative.md");
    flag("improvements.envelope", "improvements.host_envelope", [](auto& p) -> auto& { return p.improvements.host_envelope; },
         "the tracker's vertical integral respects the host's envelope", "Table 3.7, docs/deliberative.md");
    flag("improvements.fallback", "improvements.fallback", [](auto& p) -> auto& { return p.improvements.fallback; },
         "with no safe candidate, manoeuvre commands judged on the predicted response", "docs/deliberative.md");
    flag("improvements.accel", "improvements.intruder_acceleration",
         [](auto& p) -> auto& { return p.improvements.intruder_acceleration; },
         "the intruder's estimated acceleration in the Assessor's predictions", "docs/deliberative.md");
    flag("improvements.detect10", "improvements.fast_detection", [](auto& p) -> auto& { return p.improvements.fast_detection; },
         "detection and state machine at the tracker rate (not a TPX ingredient)", "docs/deliberative.md");
    flag("improvements.blind", "improvements.track_loss_clearance",
         [](auto& p) -> auto& { return p.improvements.track_loss_clearance; },
         "track-loss-aware clearance (not a TPX ingredient)", "docs/deliberative.md");
    flag("improvements.pathrate", "improvements.planner_flight_path_rate",
         [](auto& p) -> auto& { return p.improvements.planner_flight_path_rate; },
         "the planner bounds the flight-path rate at the collocation points (extra, not a TPX ingredient)",
         "docs/deliberative.md");
    flag("improvements.between", "improvements.planner_between_points",
         [](auto& p) -> auto& { return p.improvements.planner_between_points; },
         "the planner checks the obstacle row between collocation points (extra, not a TPX ingredient)",
         "docs/deliberative.md");
    g.integer("between_points_substeps", "between_points_substeps",
              [](auto& p) -> auto& { return p.between_points_substeps; },
              {.lo = 1, .hi = 20, .doc = "instants inside each planner interval checked by +between", .ref = "docs/deliberative.md"});
    num("error_budget.sigma_multiplier", "error_budget.sigma_multiplier",
        [](auto& p) -> auto& { return p.error_budget.sigma_multiplier; },
        {.lo = 0, .hi = 10, .doc = "k: margins are k sigma of the track's errors", .ref = "§5.2.2"});
    num("error_budget.intruder_vertical_accel_mps2", "error_budget.intruder_vertical_accel_mps2",
        [](auto& p) -> auto& { return p.error_budget.intruder_vertical_accel_mps2; },
        {.unit = unit::mps2, .lo = 0, .hi = 50, .doc = "unpredicted intruder vertical acceleration absorbed", .ref = "Table 4.2"});
    num("error_budget.host_vertical_lag_s", "error_budget.host_vertical_lag_s",
        [](auto& p) -> auto& { return p.error_budget.host_vertical_lag_s; },
        {.unit = unit::s, .lo = 0, .hi = 60, .doc = "the host's vertical response lag", .ref = "Table 3.7"});
    num("error_budget.growth_offset_max_s", "error_budget.growth_offset_max_s",
        [](auto& p) -> auto& { return p.error_budget.growth_offset_max_s; },
        {.unit = unit::s, .lo = 0, .hi = 600, .doc = "cap of the growth offset", .ref = "docs/deliberative.md"});
    num("error_budget.accel_time_max_s", "error_budget.accel_time_max_s",
        [](auto& p) -> auto& { return p.error_budget.accel_time_max_s; },
        {.unit = unit::s, .lo = 0, .hi = 60, .doc = "the acceleration acts over at most this much prediction", .ref = "docs/deliberative.md"});
    num("error_budget.accel_window_s", "error_budget.accel_window_s",
        [](auto& p) -> auto& { return p.error_budget.accel_window_s; },
        {.unit = unit::s, .lo = 0, .hi = 30, .lo_open = true, .doc = "window of the intruder acceleration estimate", .ref = "docs/deliberative.md"});
    num("error_budget.accel_projection_max_s", "error_budget.accel_projection_max_s",
        [](auto& p) -> auto& { return p.error_budget.accel_projection_max_s; },
        {.unit = unit::s, .lo = 0, .hi = 60, .doc = "the estimate is applied for at most this long", .ref = "docs/deliberative.md"});
    num("error_budget.reacquisition_settle_s", "error_budget.reacquisition_settle_s",
        [](auto& p) -> auto& { return p.error_budget.reacquisition_settle_s; },
        {.unit = unit::s, .lo = 0, .hi = 60, .doc = "+blind: a re-acquired track counts after this long", .ref = "Figure 3.17"});
    num("error_budget.tracking_tolerance_ft", "error_budget.tracking_tolerance_m",
        [](auto& p) -> auto& { return p.error_budget.tracking_tolerance_m; },
        {.unit = unit::ft, .lo = 0, .hi = 3e5, .lo_open = true, .doc = "a candidate is safe only while the host is this close to it",
         .ref = "docs/deliberative.md"});
    num("fallback.response.tau_track_s", "fallback.response.tau_track_s",
        [](auto& p) -> auto& { return p.fallback.response.tau_track_s; },
        {.unit = unit::s, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "the logic's model of tau_heading", .ref = "eq. 3.4.23"});
    num("fallback.response.tau_flight_path_s", "fallback.response.tau_flight_path_s",
        [](auto& p) -> auto& { return p.fallback.response.tau_flight_path_s; },
        {.unit = unit::s, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "the logic's model of tau_gamma", .ref = "eq. 3.4.23"});
    num("fallback.response.tau_speed_s", "fallback.response.tau_speed_s",
        [](auto& p) -> auto& { return p.fallback.response.tau_speed_s; },
        {.unit = unit::s, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "the logic's model of tau_airspeed", .ref = "eq. 3.4.23"});
    num("fallback.response.turn_rate_max_deg_s", "fallback.response.turn_rate_max_rad_s",
        [](auto& p) -> auto& { return p.fallback.response.turn_rate_max_rad_s; },
        {.unit = unit::deg_s, .lo = 0, .hi = 180, .lo_open = true, .doc = "largest turn rate", .ref = "Table 3.7"});
    num("fallback.response.bank_max_deg", "fallback.response.bank_max_rad",
        [](auto& p) -> auto& { return p.fallback.response.bank_max_rad; },
        {.unit = unit::deg, .lo = 0, .hi = 85, .lo_open = true, .doc = "bank limit of a coordinated turn", .ref = "Table B.1"});
    num("fallback.response.bank_rate_max_deg_s", "fallback.response.bank_rate_max_rad_s",
        [](auto& p) -> auto& { return p.fallback.response.bank_rate_max_rad_s; },
        {.unit = unit::deg_s, .lo = 0, .hi = 180, .lo_open = true, .doc = "bank-rate limit", .ref = "Table B.1"});
    num("fallback.response.flight_path_rate_max_deg_s", "fallback.response.flight_path_rate_max_rad_s",
        [](auto& p) -> auto& { return p.fallback.response.flight_path_rate_max_rad_s; },
        {.unit = unit::deg_s, .lo = 0, .hi = 90, .lo_open = true, .doc = "flight-path-rate limit", .ref = "Table 3.7 note b"});
    num("fallback.response.speed_rate_max_ft_s2", "fallback.response.speed_rate_max_mps2",
        [](auto& p) -> auto& { return p.fallback.response.speed_rate_max_mps2; },
        {.unit = unit::ft_s2, .lo = 0, .hi = 1000, .lo_open = true, .doc = "speed-rate limit", .ref = "Table 3.7"});
    num("fallback.response.vertical_speed_max_ft_min", "fallback.response.vertical_speed_max_mps",
        [](auto& p) -> auto& { return p.fallback.response.vertical_speed_max_mps; },
        {.unit = unit::ft_min, .lo = 0, .hi = 1e5, .lo_open = true, .doc = "envelope protection of the vertical speed", .ref = "Table 3.7"});
    num("fallback.turn_deg", "fallback.turn_rad", [](auto& p) -> auto& { return p.fallback.turn_rad; },
        {.unit = unit::deg, .lo = 0, .hi = 180, .lo_open = true, .doc = "track change of the hard turns", .ref = "docs/deliberative.md"});
    num("fallback.horizon_s", "fallback.horizon_s", [](auto& p) -> auto& { return p.fallback.horizon_s; },
        {.unit = unit::s, .lo = 0, .hi = 120, .lo_open = true, .doc = "prediction horizon of the fallback", .ref = "docs/deliberative.md"});
    num("fallback.dt_s", "fallback.dt_s", [](auto& p) -> auto& { return p.fallback.dt_s; },
        {.unit = unit::s, .lo = 0, .hi = 120, .lo_open = true, .doc = "prediction and scoring step (<= fallback.horizon_s)",
         .ref = "docs/deliberative.md"});
    num("fallback.switch_margin", "fallback.switch_margin", [](auto& p) -> auto& { return p.fallback.switch_margin; },
        {.lo = 0, .hi = 10, .doc = "another command must beat the held one's normalised miss by this", .ref = "docs/deliberative.md"});
    return g;
  }();
  return r;
}

namespace {
}  // namespace

int DeliberativeParams::tracker_steps_per_plan() const {
  return static_cast<int>(std::lround(planning_period_s() / tracker.period_s()));
}

std::vector<std::string> DeliberativeParams::validate() const {
  std::vector<std::string> errors = deliberative_registry().validate(*this);
  // The relations between fields the per-field ranges cannot say.
  for (std::string& e : baseline.relation_errors()) errors.push_back(std::move(e));
  for (const std::string& e : planner.relation_errors()) errors.push_back("planner." + e);
  if (std::isfinite(tracker.rate_hz) && tracker.rate_hz > 0.0 && std::isfinite(baseline.update_rate_hz) &&
      baseline.update_rate_hz > 0.0) {
    // The state machine and the planner run on every n-th tracker update.
    const double ratio = planning_period_s() / tracker.period_s();
    check(errors, std::lround(ratio) >= 1 && std::abs(ratio - std::lround(ratio)) < 1e-9,
          "update_rate_hz = " + number_text(baseline.update_rate_hz) + " (the planning rate): the planning period must be a " +
              "whole multiple (>= 1) of the tracker period (tracker.rate_hz = " + number_text(tracker.rate_hz) + ")");
  }
  for (const auto& [g, name] : {std::pair{&tracker.along, "tracker.along"}, {&tracker.cross, "tracker.cross"},
                                {&tracker.vertical, "tracker.vertical"}})
    check(errors, g->lower < g->upper, std::string(name) + ": allowed lower < upper");
  check(errors, fallback.dt_s <= fallback.horizon_s, "fallback.dt_s: allowed <= fallback.horizon_s");
  return errors;
}

DeliberativeParams DeliberativeParams::from_name(const std::string& name) {
  return from_name(name, DeliberativeParams{});
}

DeliberativeParams DeliberativeParams::from_name(const std::string& name, const DeliberativeParams& base) {
  static const std::regex pattern(
      R"(^CAS-([0-9]+(?:\.[0-9]+)?)-([0-9]+(?:\.[0-9]+)?)-TP(X?)((?:[+~][a-z][a-z0-9]*)*)(?:@([0-9]+(?:\.[0-9]+)?)Hz)?$)");
  check_logic_name_length(name);
  std::smatch m;
  if (!std::regex_match(name, m, pattern)) {
    throw std::invalid_argument("logic name \"" + name + "\": " + kNameForm);
  }
  DeliberativeParams p = base;
  p.baseline = BaselineParams::cas(std::stod(m[1].str()), std::stod(m[2].str()), base.baseline);
  if (m[5].matched) p.baseline.update_rate_hz = std::stod(m[5].str());
  // TP starts from the thesis's logic and adds (+), TPX from the improved one and removes (~).
  const bool improved = m[3].length() > 0;
  p.improvements = improved ? all_improvements() : Improvements{};
  const std::string list = m[4].str();
  const std::vector<bool*> flags = ingredient_flags(p.improvements);
  std::vector<bool> named(flags.size(), false);
  for (std::size_t at = 0; at < list.size();) {
    const char op = list[at];
    const std::size_t end = list.find_first_of("+~", at + 1);
    const std::string ingredient = list.substr(at + 1, end == std::string::npos ? std::string::npos : end - at - 1);
    at = end == std::string::npos ? list.size() : end;
    const auto extra = std::find_if(std::begin(kExtras), std::end(kExtras),
                                    [&](const Extra& e) { return ingredient == e.name; });
    if (extra != std::end(kExtras)) {
      if (op != '+')
        throw std::invalid_argument("logic name \"" + name + "\": " + extra->name + " is added with +, never removed");
      bool& flag = p.improvements.*(extra->flag);
      if (flag) throw std::invalid_argument("logic name \"" + name + "\": ingredient \"" + ingredient + "\" named twice");
      flag = true;
      continue;
    }
    if ((op == '+') == improved) {
      throw std::invalid_argument("logic name \"" + name + "\": " + (improved ? "-TPX removes ingredients with ~"
                                                                              : "-TP adds ingredients with +"));
    }
    const auto& names = ingredient_names();
    const auto it = std::find(names.begin(), names.end(), ingredient);
    if (it == names.end()) {
      std::string allowed, nearest;
      std::size_t nearest_distance = 3;  // a slip of a letter or two, not another word
      for (const auto* list_of : {&names, &extra_names()})
        for (const std::string& n : *list_of) {
          allowed += (allowed.empty() ? "" : ", ") + n;
          if (const std::size_t d = edit_distance(ingredient, n); d < nearest_distance) nearest_distance = d, nearest = n;
        }
      throw std::invalid_argument("logic name \"" + name + "\": ingredient \"" + ingredient + "\": allowed " + allowed +
                                  " (the last " + std::to_string(extra_names().size()) + " only with +)" +
                                  (nearest.empty() ? "" : "; did you mean \"" + nearest + "\"?"));
    }
    const auto k = static_cast<std::size_t>(it - names.begin());
    if (named[k]) throw std::invalid_argument("logic name \"" + name + "\": ingredient \"" + ingredient + "\" named twice");
    named[k] = true;
    *flags[k] = !improved;
  }
  const std::vector<std::string> errors = p.validate();
  if (!errors.empty()) throw std::invalid_argument("logic name \"" + name + "\": " + joined_messages(errors));
  return p;
}

Improvements DeliberativeParams::all_improvements() {
  Improvements i;
  for (bool* flag : ingredient_flags(i)) *flag = true;
  return i;
}

const std::vector<std::string>& DeliberativeParams::ingredient_names() {
  static const std::vector<std::string> names = {"volume", "reactive", "hysteresis", "dense", "envelope", "fallback", "accel"};
  return names;
}

const std::vector<std::string>& DeliberativeParams::extra_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const Extra& e : kExtras) v.emplace_back(e.name);
    return v;
  }();
  return names;
}

std::string DeliberativeParams::name() const {
  std::string s = "CAS-" + number_text(baseline.detection.time_threshold_s) + "-" +
                  number_text(baseline.detection.distance_threshold_m / units::ft) + "-TP";
  // The shorter of "TP+on..." and "TPX~off..." (ties: TP+).
  Improvements copy = improvements;
  const std::vector<bool*> flags = ingredient_flags(copy);
  std::string added, removed;
  for (std::size_t k = 0; k < flags.size(); ++k) {
    (*flags[k] ? added : removed) += (*flags[k] ? "+" : "~") + ingredient_names()[k];
  }
  const auto on = static_cast<std::size_t>(std::count_if(flags.begin(), flags.end(), [](bool* f) { return *f; }));
  s += on * 2 <= flags.size() ? added : "X" + removed;
  for (const Extra& e : kExtras)
    if (improvements.*(e.flag)) s += std::string("+") + e.name;
  if (std::abs(baseline.update_rate_hz - 2.0) > 1e-12) s += "@" + number_text(baseline.update_rate_hz) + "Hz";
  return s;
}

bool looks_like_deliberative_name(const std::string& name) {
  return name.rfind("CAS-", 0) == 0 && name.find("-TP") != std::string::npos;
}

}  // namespace cafarm
