#include "logic/baseline/baseline_params.hpp"

#include "core/validation.hpp"
#include "logic/logic.hpp"  // check_logic_name_length

#include <algorithm>
#include <cmath>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace cafarm {

namespace {

constexpr const char* kNameForm =
    "expected \"CAS-<time threshold s>-<distance threshold ft>\" with an optional "
    "\"@<update rate>Hz\", numbers > 0 (e.g. CAS-30-500, CAS-15-6560, CAS-30-500@2Hz)";


}  // namespace

const params::Registry<BaselineParams>& baseline_registry() {
  using namespace params;
  static const Registry<BaselineParams> r = [] {
    Registry<BaselineParams> g;
    g.mount("", "detection.", detection_registry(), [](auto& p) -> auto& { return p.detection; })
        // At least one update every 10 s (a 50 s window needs several), at most the 1000 Hz a 1 ms step allows.
        .number("update_rate_hz", "update_rate_hz", [](auto& p) -> auto& { return p.update_rate_hz; },
                {.unit = unit::hz, .lo = 0.1, .hi = 1000, .doc = "update rate of the logic (the planning rate of a deliberative logic)",
                 .ref = "§6.3, Table 6.2"})
        .number("bubble_radius_ft", "bubble_radius_m", [](auto& p) -> auto& { return p.bubble_radius_m; },
                {.unit = unit::ft, .lo = 0, .hi = 1e6, .lo_open = true, .doc = "R': enlarged safety bubble of the resolution",
                 .ref = "§3.6.2, Table 3.8"})
        .number("limits.speed_min_kt", "limits.speed_min_mps", [](auto& p) -> auto& { return p.limits.speed_min_mps; },
                {.unit = unit::kt, .lo = 0, .hi = 1000, .lo_open = true, .doc = "lowest inertial speed of a resolution",
                 .ref = "Table 3.8, Table B.1"})
        .number("limits.speed_max_kt", "limits.speed_max_mps", [](auto& p) -> auto& { return p.limits.speed_max_mps; },
                {.unit = unit::kt, .lo = 0, .hi = 1000, .lo_open = true, .doc = "highest inertial speed of a resolution (> limits.speed_min_kt)",
                 .ref = "Table 3.8, Table B.1"})
        .number("limits.vertical_speed_min_ft_min", "limits.vertical_speed_min_mps",
                [](auto& p) -> auto& { return p.limits.vertical_speed_min_mps; },
                {.unit = unit::ft_min, .lo = -1e5, .hi = 0, .doc = "lowest vertical speed of a resolution (positive up)",
                 .ref = "Table 3.8"})
        .number("limits.vertical_speed_max_ft_min", "limits.vertical_speed_max_mps",
                [](auto& p) -> auto& { return p.limits.vertical_speed_max_mps; },
                {.unit = unit::ft_min, .lo = 0, .hi = 1e5, .doc = "highest vertical speed of a resolution", .ref = "Table 3.8"})
        .number("clear_range_ft", "clear_range_m", [](auto& p) -> auto& { return p.clear_range_m; },
                {.unit = unit::ft, .lo = 0, .hi = 1e6, .doc = "range beyond which a threat counts as cleared",
                 .ref = "Table 3.6, Table 3.8"})
        .number("clear_confirm_time_s", "clear_confirm_time_s", [](auto& p) -> auto& { return p.clear_confirm_time_s; },
                {.unit = unit::s, .lo = 0, .hi = 600, .doc = "how long Conflict Resolved must hold to clear (open; calibrated)",
                 .ref = "Table 3.8, docs/calibration.md"})
        .number("extrapolation_error_rate_mps", "extrapolation_error_rate_mps",
                [](auto& p) -> auto& { return p.extrapolation_error_rate_mps; },
                {.unit = unit::mps, .lo = 0, .hi = 1e3, .doc = "widening of the clearance on an extrapolated track, per s of age (+blind)",
                 .ref = "not in the thesis"})
        .number("extrapolation_error_accel_mps2", "extrapolation_error_accel_mps2",
                [](auto& p) -> auto& { return p.extrapolation_error_accel_mps2; },
                {.unit = unit::mps2, .lo = 0, .hi = 100, .doc = "the same, from an unseen acceleration (+blind)",
                 .ref = "not in the thesis"})
        .number("extrapolation_error_accel_time_max_s", "extrapolation_error_accel_time_max_s",
                [](auto& p) -> auto& { return p.extrapolation_error_accel_time_max_s; },
                {.unit = unit::s, .lo = 0, .hi = 600, .doc = "longest time the unseen acceleration acts", .ref = "not in the thesis"})
        .number("indeterminate_xi_rad", "indeterminate_xi_rad", [](auto& p) -> auto& { return p.indeterminate_xi_rad; },
                {.unit = unit::rad, .lo = 0, .hi = 0.1, .hi_open = true,
                 .doc = "below this angle between r and V_AB the tangential solution is indeterminate", .ref = "eq. 3.6.14"})
        .boolean("predicted_track_valid", "predicted_track_valid", [](auto& p) -> auto& { return p.predicted_track_valid; },
                 "a coasting (Predicted_Track) track counts as valid for the FOR guards", "Figure 3.17, Table 3.6")
        .boolean("redetection_counts_as_new_conflict", "redetection_counts_as_new_conflict",
                 [](auto& p) -> auto& { return p.redetection_counts_as_new_conflict; },
                 "a conflict detected again in ConflictClearance counts in N_con", "§4.3.1")
        .boolean("prefer_right_turn_on_tie", "prefer_right_turn_on_tie",
                 [](auto& p) -> auto& { return p.prefer_right_turn_on_tie; },
                 "constrained solution: turn right when both tangents need the same turn", "§3.6.2")
        .integer("fallback_heading_samples", "fallback_heading_samples",
                 [](auto& p) -> auto& { return p.fallback_heading_samples; },
                 {.lo = 8, .hi = 100000, .doc = "headings sampled when every heading is in conflict", .ref = "§3.6.2"});
    return g;
  }();
  return r;
}

std::vector<std::string> BaselineParams::validate() const {
  std::vector<std::string> errors = baseline_registry().validate(*this);
  for (std::string& e : relation_errors()) errors.push_back(std::move(e));
  return errors;
}

std::vector<std::string> BaselineParams::relation_errors() const {
  std::vector<std::string> errors;
  const ResolutionLimits& l = limits;
  check(errors, l.speed_max_mps > l.speed_min_mps,
        "limits.speed_max_kt = " + number_text(l.speed_max_mps / units::kt) +
            ": allowed > limits.speed_min_kt (" + number_text(l.speed_min_mps / units::kt) + ")");
  // A kept vertical speed must leave room for a horizontal speed (constrained solution).
  check(errors,
        std::max(std::abs(l.vertical_speed_min_mps), std::abs(l.vertical_speed_max_mps)) < l.speed_min_mps,
        "limits: the largest |vertical speed| must be below limits.speed_min_kt");
  return errors;
}

BaselineParams BaselineParams::cas(double time_threshold_s, double distance_threshold_ft) {
  return cas(time_threshold_s, distance_threshold_ft, BaselineParams{});
}

BaselineParams BaselineParams::cas(double time_threshold_s, double distance_threshold_ft,
                                   const BaselineParams& base) {
  BaselineParams p = base;
  p.detection.time_threshold_s = time_threshold_s;
  p.detection.distance_threshold_m = distance_threshold_ft * units::ft;
  return p;
}

BaselineParams BaselineParams::from_name(const std::string& name) { return from_name(name, BaselineParams{}); }

namespace {
const std::regex& name_pattern() {
  static const std::regex pattern(R"(^CAS-([0-9]+(?:\.[0-9]+)?)-([0-9]+(?:\.[0-9]+)?)(?:@([0-9]+(?:\.[0-9]+)?)Hz)?$)");
  return pattern;
}
}  // namespace

BaselineParams BaselineParams::from_name(const std::string& name, const BaselineParams& base) {
  check_logic_name_length(name);
  std::smatch m;
  if (!std::regex_match(name, m, name_pattern())) {
    throw std::invalid_argument("logic name \"" + name + "\": " + kNameForm);
  }
  BaselineParams p = cas(std::stod(m[1].str()), std::stod(m[2].str()), base);
  if (m[3].matched) p.update_rate_hz = std::stod(m[3].str());
  const std::vector<std::string> errors = p.validate();
  if (!errors.empty()) throw std::invalid_argument("logic name \"" + name + "\": " + joined_messages(errors));
  return p;
}

std::string BaselineParams::name() const {
  std::string s = "CAS-" + number_text(detection.time_threshold_s) + "-" +
                  number_text(detection.distance_threshold_m / units::ft);
  if (std::abs(update_rate_hz - 10.0) > 1e-12) s += "@" + number_text(update_rate_hz) + "Hz";
  return s;
}

bool looks_like_baseline_name(const std::string& name) { return name.rfind("CAS-", 0) == 0; }

bool matches_baseline_name_form(const std::string& name) { return std::regex_match(name, name_pattern()); }

}  // namespace cafarm
