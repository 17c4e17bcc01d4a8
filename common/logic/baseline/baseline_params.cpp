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

std::vector<std::string> BaselineParams::validate() const {
  std::vector<std::string> errors = detection.validate("detection.");
  auto finite_positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  // At least one update every 10 s (a 50 s encounter window needs several), at most the 1000 Hz a 1 ms step allows.
  check(errors, finite_positive(update_rate_hz) && update_rate_hz >= 0.1 && update_rate_hz <= 1000.0,
        "update_rate_hz = " + number_text(update_rate_hz) + ": allowed [0.1, 1000] Hz");
  check(errors, finite_positive(bubble_radius_m),
        "bubble_radius_m = " + number_text(bubble_radius_m / units::ft) + " ft: allowed > 0");
  const ResolutionLimits& l = limits;
  check(errors, std::isfinite(l.speed_min_mps) && l.speed_min_mps > 0.0,
        "limits.speed_min_mps = " + number_text(l.speed_min_mps / units::kt) + " kt: allowed > 0");
  check(errors, std::isfinite(l.speed_max_mps) && l.speed_max_mps > l.speed_min_mps,
        "limits.speed_max_mps = " + number_text(l.speed_max_mps / units::kt) +
            " kt: allowed > limits.speed_min_mps (" + number_text(l.speed_min_mps / units::kt) + " kt)");
  check(errors, std::isfinite(l.vertical_speed_min_mps) && l.vertical_speed_min_mps <= 0.0,
        "limits.vertical_speed_min_mps = " + number_text(l.vertical_speed_min_mps / units::ft_per_min) +
            " ft/min: allowed <= 0");
  check(errors, std::isfinite(l.vertical_speed_max_mps) && l.vertical_speed_max_mps >= 0.0,
        "limits.vertical_speed_max_mps = " + number_text(l.vertical_speed_max_mps / units::ft_per_min) +
            " ft/min: allowed >= 0");
  // A kept vertical speed must leave room for a horizontal speed (constrained solution).
  check(errors,
        std::max(std::abs(l.vertical_speed_min_mps), std::abs(l.vertical_speed_max_mps)) < l.speed_min_mps,
        "limits: the largest |vertical speed| must be below limits.speed_min_mps");
  check(errors, std::isfinite(clear_range_m) && clear_range_m >= 0.0,
        "clear_range_m = " + number_text(clear_range_m / units::ft) + " ft: allowed >= 0");
  check(errors, std::isfinite(clear_confirm_time_s) && clear_confirm_time_s >= 0.0,
        "clear_confirm_time_s = " + number_text(clear_confirm_time_s) + " s: allowed >= 0");
  check(errors, std::isfinite(extrapolation_error_rate_mps) && extrapolation_error_rate_mps >= 0.0,
        "extrapolation_error_rate_mps = " + number_text(extrapolation_error_rate_mps) + " m/s: allowed >= 0");
  check(errors, std::isfinite(extrapolation_error_accel_mps2) && extrapolation_error_accel_mps2 >= 0.0,
        "extrapolation_error_accel_mps2 = " + number_text(extrapolation_error_accel_mps2) + " m/s^2: allowed >= 0");
  check(errors,
        std::isfinite(extrapolation_error_accel_time_max_s) && extrapolation_error_accel_time_max_s >= 0.0,
        "extrapolation_error_accel_time_max_s = " + number_text(extrapolation_error_accel_time_max_s) +
            " s: allowed >= 0");
  check(errors, std::isfinite(indeterminate_xi_rad) && indeterminate_xi_rad >= 0.0 && indeterminate_xi_rad < 0.1,
        "indeterminate_xi_rad = " + number_text(indeterminate_xi_rad) + ": allowed [0, 0.1) rad");
  check(errors, fallback_heading_samples >= 8 && fallback_heading_samples <= 100000,
        "fallback_heading_samples = " + std::to_string(fallback_heading_samples) + ": allowed [8, 100000]");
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

BaselineParams BaselineParams::from_name(const std::string& name, const BaselineParams& base) {
  static const std::regex pattern(R"(^CAS-([0-9]+(?:\.[0-9]+)?)-([0-9]+(?:\.[0-9]+)?)(?:@([0-9]+(?:\.[0-9]+)?)Hz)?$)");
  check_logic_name_length(name);
  std::smatch m;
  if (!std::regex_match(name, m, pattern)) {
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

}  // namespace cafarm
