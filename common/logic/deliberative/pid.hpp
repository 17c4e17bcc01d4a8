#pragma once
// The PID loop of the Trajectory Tracker with output saturation and
// anti-windup (thesis Figure 6.8, Table 6.1), discrete at the tracker period.
//
// In:  error e, its rate e-dot (computed analytically, eq. 6.2.3), step dt [s].
// Out: u = sat(Kp e + I + Kd e-dot), I the integral term in output units.
// State: PidState (the integral term).
// Integration is forward Euler after the output is formed:
//   clamping:         I += dt Ki e, unless u is saturated and Ki e pushes further out;
//   back_calculation: I += dt (Ki e + K_b (u_sat - u)).
#include "logic/deliberative/deliberative_params.hpp"

namespace cafarm {

struct PidState {
  double integral = 0.0;  // I [output unit]
};

struct PidStep {
  PidState state;
  double output = 0.0;     // saturated u
  bool saturated = false;  // u_unsat was outside [lower, upper]
};

PidStep pid_step(const PidGains& gains, AntiWindup anti_windup, double back_calculation_gain,
                 const PidState& state, double error, double error_rate, double dt_s);

}  // namespace cafarm
