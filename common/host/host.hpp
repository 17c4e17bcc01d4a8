#pragma once
// Host aircraft system model (thesis §3.4, Appendix B): a BAe Jetstream 31 as a
// 3-DoF point mass (eq. 3.4.1) with BADA 3 thrust (eq. 3.4.2-3.4.3), a
// parabolic drag polar and ISA density (eq. 3.4.4-3.4.5), the performance limits
// of eq. 3.4.6-3.4.8, flown by the NDI manoeuvre autopilot of §3.4.3.
//
// In:  ManoeuvreCommand c = [Vg, chi, Vv] (ground referenced, from the encounter
//      model or the collision avoidance logic), held over one step.
// Out: HostNavigation x_nav (eq. 3.4.12-3.4.14), HostFeedback x_fbk (eq. 3.4.11).
// State: HostState (x_AC of eq. 3.4.9b plus the applied controls u_AC of 3.4.9c).
//
// One step = autopilot (command interpreter, envelope protection, desired
// dynamics, dynamic inversion, constraint handling) at the start of the step,
// then the controls are held constant while RK4 integrates the dynamics.
// Coefficients not printed in Table B.1: ../shared/reference/js31.md and
// docs/assumptions/aircraft.md.
#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "core/frames.hpp"
#include "core/signals.hpp"
#include "core/param_registry.hpp"
#include "core/units.hpp"

namespace cafarm {

class RandomStream;

struct HostParams {
  // --- Airframe (Table B.1) ---
  double mass_kg = 6200.0;        // m, reference mass, constant (assumption 1 of §3.4.1)
  double wing_area_m2 = 25.2;     // S

  // --- BADA 3 turboprop thrust, JS32 record (eq. 3.4.3; js31.md) ---
  double thrust_ctc1_W = 1798000.0 * units::kt;  // C_Tc,1 = 1 798 000 kt N (turboprop: power-like)
  double thrust_ctc2_m = 68842.0 * units::ft;    // C_Tc,2 = 68 842 ft
  double thrust_ctc3_N = 0.0;                    // C_Tc,3
  double thrust_ctcr = 0.95;                     // C_Tcr, max cruise / max climb thrust (BADA global)

  // --- Aerodynamics (eq. 3.4.5), constant over Mach (no look-up tables) ---
  double drag_cd0 = 0.017637;             // C_D0 (BADA C_D0,CR)
  double drag_k = 0.056015;               // k (BADA C_D2,CR)
  double lift_cl0 = 0.306;                // C_L0 = C_L,max - C_L_alpha alpha_max (js31.md rule, unrounded)
  double lift_cl_alpha_per_rad = 5.0;     // C_L_alpha [1/rad] (DATCOM, aspect ratio 10)

  // --- Performance limits (eq. 3.4.6-3.4.8, Table B.1) ---
  double alpha_min_rad = -3.0 * units::deg;
  double alpha_max_rad = 15.0 * units::deg;
  double bank_max_rad = 45.0 * units::deg;              // |mu| <= bank_max
  double bank_rate_max_rad_s = 15.0 * units::deg_per_s;  // |mu_dot| <= bank_rate_max
  double load_factor_max_structural = 2.5;               // n_z,max^str
  double load_factor_min_structural = -1.0;              // not in the thesis (open value)
  double load_factor_rate_max_per_s = std::numeric_limits<double>::infinity();  // none in the thesis
  double throttle_min = 0.0;                             // eq. 3.4.6
  double throttle_max = 1.0;
  double throttle_rate_max_per_s = std::numeric_limits<double>::infinity();     // none in the thesis
  double altitude_max_m = 25000.0 * units::ft;           // h_max (eq. 3.4.7)
  double airspeed_min_mps = 70.0;                        // V_a,min (eq. 3.4.7)
  double airspeed_max_mps = 150.0;                       // V_a,max

  // --- Manoeuvre autopilot (§3.4.3, Table 3.7) ---
  // Desired dynamics gains K = 1/tau (eq. 3.4.23).
  double tau_airspeed_s = 5.0;
  double tau_heading_s = 2.0;
  double tau_flight_path_s = 2.0;
  // Flight control system: limits on the virtual control v (eq. 3.4.15).
  double airspeed_rate_max_mps2 = 2.0 * units::ft_per_s2;     // |V_a_dot| [m/s^2]
  double turn_rate_max_rad_s = 9.0 * units::deg_per_s;        // |chi_dot|
  double flight_path_rate_max_rad_s = 0.582 * units::deg_per_s;  // |gamma_dot| (Table 3.7 note b)
  // Envelope protection on the reference r (Table 3.7).
  double protect_airspeed_min_mps = 137.0 * units::kt;
  double protect_airspeed_max_mps = 290.0 * units::kt;
  double protect_vertical_speed_min_mps = -2000.0 * units::ft_per_min;
  double protect_vertical_speed_max_mps = 2000.0 * units::ft_per_min;
  // Not in the thesis (its eq. 3.4.23 is proportional only, so ramps are
  // tracked with a constant lag, Figure B.5). When on, the rate of the
  // reference since the previous step is added to v = K (r - y) in each channel
  // whose reference rate is within the flight-control limit (a feasible ramp);
  // larger jumps (step commands) get no feed-forward. Default off.
  bool reference_feedforward = false;

  // --- Environment ---
  Vec3 wind_mps = Vec3::Zero();  // steady wind nu_W [m/s] @frame N (eq. 3.4.1; thesis: none)

  // --- Integration ---
  double dt_s = 0.1;  // default step for callers; step() takes its own dt

  // --- Navigation error epsilon (eq. 3.4.12); the thesis's experiments have none ---
  bool navigation_noise = false;
  double nav_sigma_position_m = 5.0;                 // per NED axis
  double nav_sigma_velocity_mps = 0.1;               // per NED axis
  double nav_sigma_attitude_rad = 0.2 * units::deg;  // roll, pitch, yaw

  // The airspeeds the autopilot's reference can take: the envelope protection
  // within the aircraft's limits (eq. 3.4.7, Table 3.7).
  double reference_airspeed_min_mps() const { return std::max(protect_airspeed_min_mps, airspeed_min_mps); }
  double reference_airspeed_max_mps() const { return std::min(protect_airspeed_max_mps, airspeed_max_mps); }

  // Empty when valid; otherwise one readable message per offending field.
  std::vector<std::string> validate() const;
};

// The declaration of the host model's parameters (docs/parameters.md; not
// settable from a sweep: every campaign flies the thesis's Jetstream 31).
// wind_mps (a vector; the thesis has none) is not a key.
const params::Registry<HostParams>& host_registry();

// Reference r of the desired dynamics (eq. 3.4.23) after envelope protection.
struct HostReference {
  double airspeed_mps = 0.0;
  double heading_rad = 0.0;
  double flight_path_rad = 0.0;
};

// x_AC (eq. 3.4.9b) and u_AC (eq. 3.4.9c), plus autopilot memory.
struct HostState {
  Vec3 position_m = Vec3::Zero();  // p_H [m] @frame N (p_D = -h)
  double airspeed_mps = 0.0;       // V_a, true airspeed
  double heading_rad = 0.0;        // chi_a, aerodynamic heading, (-pi, pi]
  double flight_path_rad = 0.0;    // gamma_a, aerodynamic flight-path angle
  // Controls applied over the last step (u^cmd of Algorithm 3.1); they are
  // also u^est,DI of eq. 3.4.18, since with a perfect model the inversion of
  // the fed-back derivatives returns exactly the applied controls.
  double throttle = 0.0;     // T_bar in [0, 1]
  double load_factor = 1.0;  // n_z = L / (m g)
  double bank_rad = 0.0;     // mu
  // Virtual control v = [V_a_dot, chi_dot, gamma_dot]^ref,DD of the last
  // autopilot update (eq. 3.4.16, 3.4.20); kept for logging.
  Vec3 virtual_control = Vec3::Zero();
  // Reference r of the last autopilot update (for reference_feedforward).
  HostReference last_reference;
  bool has_last_reference = false;
  double time_s = 0.0;  // simulation time [s]
};

// x_fbk (eq. 3.4.11): altitude, tracked outputs y (eq. 3.4.10) and their rates.
struct HostFeedback {
  double altitude_m = 0.0;
  double airspeed_mps = 0.0;
  double heading_rad = 0.0;
  double flight_path_rad = 0.0;
  double airspeed_rate_mps2 = 0.0;
  double heading_rate_rad_s = 0.0;
  double flight_path_rate_rad_s = 0.0;
};

class HostAircraft {
 public:
  // Throws std::invalid_argument listing validate()'s messages.
  explicit HostAircraft(HostParams params);

  const HostParams& params() const { return params_; }

  // Steady straight flight at the commanded ground speed, track and vertical
  // speed (after the command interpreter and envelope protection, so that
  // step() with the same command keeps it): mu = 0, n_z = cos(gamma_a),
  // throttle for V_a_dot = 0 (clamped to its range).
  HostState trim(const Vec3& position_m, const ManoeuvreCommand& command) const;

  // One autopilot update then one RK4 step of dt_s with the controls held.
  void step(HostState& state, const ManoeuvreCommand& command, double dt_s) const;

  // x_nav without error (eq. 3.4.13-3.4.14): phi = mu, theta = alpha + gamma_a, psi = chi_a;
  // velocity is inertial (airspeed vector plus wind).
  HostNavigation navigation(const HostState& state) const;
  // x_nav = x_H + epsilon (eq. 3.4.12): Gaussian errors drawn from `noise` when
  // params.navigation_noise is on and noise != nullptr; otherwise no error.
  HostNavigation navigation(const HostState& state, RandomStream* noise) const;

  // x_fbk (eq. 3.4.11): rates from eq. 3.4.1 at the state and applied controls.
  HostFeedback feedback(const HostState& state) const;

  // Command interpreter (eq. 3.4.24) and envelope protection.
  HostReference reference(const HostState& state, const ManoeuvreCommand& command) const;

  // --- Force models, public for checks and for other models ---
  // Max climb thrust of BADA (eq. 3.4.3 without C_Tcr) [N].
  double max_climb_thrust(double airspeed_mps, double altitude_m) const;
  // T_max of eq. 3.4.3 (max cruise thrust) [N].
  double max_thrust(double airspeed_mps, double altitude_m) const;
  // n_z,max(h, V) = min(n_z,max^str, q S C_L(alpha_max) / (m g)) (js31.md, Figure B.2).
  double max_load_factor(double altitude_m, double airspeed_mps) const;
  // n_z,min(h, V) = max(n_z,min^str, q S C_L(alpha_min) / (m g)).
  double min_load_factor(double altitude_m, double airspeed_mps) const;
  // Angle of attack that gives load factor n_z (eq. 3.4.4-3.4.5a inverted).
  double angle_of_attack(double load_factor, double altitude_m, double airspeed_mps) const;

 private:
  HostParams params_;
  bool no_wind_ = true;  // fast path of the command interpreter
};

}  // namespace cafarm
