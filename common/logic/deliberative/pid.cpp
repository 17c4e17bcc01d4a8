#include "logic/deliberative/pid.hpp"

#include <algorithm>

namespace cafarm {

PidStep pid_step(const PidGains& gains, AntiWindup anti_windup, double back_calculation_gain,
                 const PidState& state, double error, double error_rate, double dt_s) {
  PidStep step{state, 0.0, false};
  const double unsaturated = gains.kp * error + state.integral + gains.kd * error_rate;
  step.output = std::clamp(unsaturated, gains.lower, gains.upper);
  step.saturated = unsaturated != step.output;
  const double integrand = gains.ki * error;
  switch (anti_windup) {
    case AntiWindup::clamping: {
      // Conditional integration: stop integrating into the saturation.
      const bool winding_up = (unsaturated > gains.upper && integrand > 0.0) ||
                              (unsaturated < gains.lower && integrand < 0.0);
      if (!winding_up) step.state.integral += dt_s * integrand;
      break;
    }
    case AntiWindup::back_calculation:
      step.state.integral += dt_s * (integrand + back_calculation_gain * (step.output - unsaturated));
      break;
  }
  return step;
}

}  // namespace cafarm
