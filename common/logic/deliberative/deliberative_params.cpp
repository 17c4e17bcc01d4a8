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


bool finite_nonnegative(double v) { return std::isfinite(v) && v >= 0.0; }
bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

void check_pid(std::vector<std::string>& errors, const PidGains& g, const std::string& field) {
  check(errors, finite_nonnegative(g.kp), field + ".kp = " + number_text(g.kp) + ": allowed >= 0");
  check(errors, finite_nonnegative(g.ki), field + ".ki = " + number_text(g.ki) + ": allowed >= 0");
  check(errors, finite_nonnegative(g.kd), field + ".kd = " + number_text(g.kd) + ": allowed >= 0");
  check(errors, std::isfinite(g.upper) && std::isfinite(g.lower) && g.lower < g.upper,
        field + ".lower/upper = " + number_text(g.lower) + "/" + number_text(g.upper) +
            ": allowed finite with lower < upper");
  check(errors, g.lower <= 0.0 && g.upper >= 0.0,
        field + ".lower/upper = " + number_text(g.lower) + "/" + number_text(g.upper) + ": must bracket 0");
}

}  // namespace

int DeliberativeParams::tracker_steps_per_plan() const {
  return static_cast<int>(std::lround(planning_period_s() / tracker.period_s()));
}

std::vector<std::string> DeliberativeParams::validate() const {
  std::vector<std::string> errors;
  for (const std::string& e : baseline.validate()) errors.push_back("baseline." + e);
  for (const std::string& e : planner.validate()) errors.push_back("planner." + e);
  const std::vector<std::string> solvers = planner::solver_names();
  if (std::find(solvers.begin(), solvers.end(), solver) == solvers.end()) {
    std::string allowed;
    for (const std::string& n : solvers) allowed += (allowed.empty() ? "" : ", ") + n;
    errors.push_back("solver = \"" + solver + "\": allowed " + allowed);
  }
  check(errors, planner_max_evaluations >= 1 && planner_max_evaluations <= 1000000,
        "planner_max_evaluations = " + std::to_string(planner_max_evaluations) + ": allowed [1, 1000000]");
  check(errors, finite_positive(trajectory_sample_s) && trajectory_sample_s <= 1.0,
        "trajectory_sample_s = " + number_text(trajectory_sample_s) + " s: allowed (0, 1]");
  check(errors, finite_positive(tracker.rate_hz) && tracker.rate_hz <= 1000.0,
        "tracker.rate_hz = " + number_text(tracker.rate_hz) + " Hz: allowed (0, 1000]");
  if (finite_positive(tracker.rate_hz) && finite_positive(baseline.update_rate_hz)) {
    // The state machine and the planner run on every n-th tracker update.
    const double ratio = planning_period_s() / tracker.period_s();
    check(errors, std::lround(ratio) >= 1 && std::abs(ratio - std::lround(ratio)) < 1e-9,
          "planning rate " + number_text(baseline.update_rate_hz) + " Hz: the planning period must be a " +
              "whole multiple (>= 1) of the tracker period (tracker.rate_hz = " + number_text(tracker.rate_hz) +
              " Hz)");
  }
  check_pid(errors, tracker.along, "tracker.along");
  check_pid(errors, tracker.cross, "tracker.cross");
  check_pid(errors, tracker.vertical, "tracker.vertical");
  check(errors, finite_nonnegative(tracker.back_calculation_gain),
        "tracker.back_calculation_gain = " + number_text(tracker.back_calculation_gain) + ": allowed >= 0");
  check(errors, finite_positive(tracker.vertical_speed_limit_mps),
        "tracker.vertical_speed_limit_mps = " + number_text(tracker.vertical_speed_limit_mps) + ": allowed > 0");
  const ErrorBudget& b = error_budget;
  check_range(errors, "error_budget.sigma_multiplier", b.sigma_multiplier, 0.0, 10.0);
  check_range(errors, "error_budget.intruder_vertical_accel_mps2", b.intruder_vertical_accel_mps2, 0.0, 50.0, false,
              "m/s^2");
  check_range(errors, "error_budget.host_vertical_lag_s", b.host_vertical_lag_s, 0.0, 60.0, false, "s");
  check_range(errors, "error_budget.growth_offset_max_s", b.growth_offset_max_s, 0.0, 600.0, false, "s");
  check_range(errors, "error_budget.accel_time_max_s", b.accel_time_max_s, 0.0, 60.0, false, "s");
  check_range(errors, "error_budget.accel_window_s", b.accel_window_s, 0.0, 30.0, true, "s");
  check_range(errors, "error_budget.accel_projection_max_s", b.accel_projection_max_s, 0.0, 60.0, false, "s");
  check_range(errors, "error_budget.reacquisition_settle_s", b.reacquisition_settle_s, 0.0, 60.0, false, "s");
  check_range(errors, "error_budget.tracking_tolerance_m", b.tracking_tolerance_m, 0.0, 1e5, true, "m");
  const ResponseModel& r = fallback.response;
  for (const auto& [value, field] : {std::pair{r.tau_track_s, "tau_track_s"}, {r.tau_flight_path_s, "tau_flight_path_s"},
                                     {r.tau_speed_s, "tau_speed_s"}, {r.turn_rate_max_rad_s, "turn_rate_max_rad_s"},
                                     {r.bank_max_rad, "bank_max_rad"}, {r.bank_rate_max_rad_s, "bank_rate_max_rad_s"},
                                     {r.flight_path_rate_max_rad_s, "flight_path_rate_max_rad_s"},
                                     {r.speed_rate_max_mps2, "speed_rate_max_mps2"},
                                     {r.vertical_speed_max_mps, "vertical_speed_max_mps"}}) {
    check_range(errors, std::string("fallback.response.") + field, value, 0.0, 1e4, true);
  }
  check(errors, between_points_substeps >= 1 && between_points_substeps <= 20,
        "between_points_substeps = " + std::to_string(between_points_substeps) + ": allowed [1, 20]");
  check_range(errors, "fallback.turn_rad", fallback.turn_rad, 0.0, 3.14159266, true, "rad");
  check_range(errors, "fallback.switch_margin", fallback.switch_margin, 0.0, 10.0);
  check_range(errors, "fallback.horizon_s", fallback.horizon_s, 0.0, 120.0, true, "s");
  check_range(errors, "fallback.dt_s", fallback.dt_s, 0.0, fallback.horizon_s, true, "s");
  const AssessorWeights& w = weights;
  check(errors, finite_nonnegative(w.direct_collision),
        "weights.direct_collision = " + number_text(w.direct_collision) + ": allowed >= 0");
  check(errors, finite_nonnegative(w.trajectory_collision),
        "weights.trajectory_collision = " + number_text(w.trajectory_collision) + ": allowed >= 0");
  check(errors, finite_nonnegative(w.flyability),
        "weights.flyability = " + number_text(w.flyability) + ": allowed >= 0");
  check(errors, finite_nonnegative(w.deviation),
        "weights.deviation = " + number_text(w.deviation) + ": allowed >= 0");
  check(errors, finite_positive(w.trajectory_collision_scale_pct),
        "weights.trajectory_collision_scale_pct = " + number_text(w.trajectory_collision_scale_pct) +
            ": allowed > 0");
  check(errors, finite_positive(w.flyability_scale_pct),
        "weights.flyability_scale_pct = " + number_text(w.flyability_scale_pct) + ": allowed > 0");
  check(errors, finite_positive(w.deviation_scale_m),
        "weights.deviation_scale_m = " + number_text(w.deviation_scale_m) + ": allowed > 0");
  check(errors, finite_nonnegative(w.violation_dead_zone_pct),
        "weights.violation_dead_zone_pct = " + number_text(w.violation_dead_zone_pct) + ": allowed >= 0");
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
      throw std::invalid_argument("logic name \"" + name + "\": ingredient \"" + ingredient +
                                  "\": allowed volume, reactive, hysteresis, dense, envelope, fallback, accel, detect10, blind");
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
