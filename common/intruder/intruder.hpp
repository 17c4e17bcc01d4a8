#pragma once
// Intruder model (thesis §3.3, Figure 3.8): command disturbance (eq. 3.3.1-3.3.2),
// limiter (eq. 3.3.3, Table 3.3 / 3.7) and kinematics (eq. 3.3.4).
//
// In:  the nominal manoeuvre command c_I = [Vg, chi, Vv] from the encounter
//      model, taken at the END of the step (nominal_command(trajectory, t + dt));
//      optionally a RandomStream for the disturbance.
// Out: IntruderTruth x_I = [p_I, v_I] (eq. 3.3.5).
// State: IntruderState (position and the limited command now in force).
//
// Between the start and the end of a step the velocity moves linearly (in NED)
// from the state's velocity to the limited command, and the position is its
// exact integral (trapezoid). A nominal trajectory whose velocity is linear
// between samples, as nominal_command() interpolates it, is therefore followed
// exactly when the disturbance is off and no limit is active.
#include <string>
#include <vector>

#include "core/frames.hpp"
#include "core/signals.hpp"
#include "core/param_registry.hpp"
#include "core/units.hpp"

namespace cafarm {

class RandomStream;

struct IntruderParams {
  // Command disturbance switch (§3.3.1): off (eq. 3.3.1) or Gaussian (eq. 3.3.2).
  // The thesis's experiments do not mention switching it on.
  bool command_disturbance = false;
  // Standard deviations of eq. 3.3.2, drawn independently every step (open values).
  double sigma_ground_speed_mps = 1.0;                    // sigma_Vg
  double sigma_track_rad = 1.0 * units::deg;              // sigma_chi
  double sigma_vertical_speed_mps = 100.0 * units::ft_per_min;  // sigma_Vv

  // Limiter (Table 3.3 / Table 3.7).
  double ground_speed_min_mps = 0.0;
  double ground_speed_max_mps = 400.0 * units::kt;
  double turn_rate_max_rad_s = 50.0 * units::deg_per_s;  // |chi_dot|
  // Table 3.7 (6000 ft/min) rather than Table 3.3 (3000 ft/min): the encounter
  // model produces intruder rates up to 6000 ft/min, which a tighter limiter
  // would cut, making the intruder miss its nominal trajectory.
  double vertical_speed_min_mps = -6000.0 * units::ft_per_min;
  double vertical_speed_max_mps = 6000.0 * units::ft_per_min;

  // Empty when valid; otherwise one readable message per offending field.
  std::vector<std::string> validate() const;
  bool operator==(const IntruderParams&) const = default;
};

// The declaration of the intruder model's parameters beside the condition's
// intruder_disturbance switch: the `intruder.*` keys of a [[conditions]] table.
const params::Registry<IntruderParams>& intruder_registry();

struct IntruderState {
  Vec3 position_m = Vec3::Zero();  // p_I [m] @frame N
  double ground_speed_mps = 0.0;   // limited command in force now (Vg)
  double track_rad = 0.0;          // chi, (-pi, pi]
  double vertical_speed_mps = 0.0; // Vv, positive up
  Vec3 velocity_mps = Vec3::Zero();  // v_I [m/s] @frame N, from the three above
  double time_s = 0.0;
};

class IntruderModel {
 public:
  // Throws std::invalid_argument listing validate()'s messages.
  explicit IntruderModel(IntruderParams params);

  const IntruderParams& params() const { return params_; }

  // State at `position_m` flying the (range-limited, undisturbed) command.
  IntruderState init(const Vec3& position_m, const ManoeuvreCommand& command) const;

  // One step of dt_s towards `nominal` (the command at the end of the step).
  // `disturbance` is used only when params.command_disturbance is on; pass
  // nullptr when it is off (a null stream with the switch on means no disturbance).
  void step(IntruderState& state, const ManoeuvreCommand& nominal, RandomStream* disturbance, double dt_s) const;

  IntruderTruth truth(const IntruderState& state) const;

  // The limiter alone (eq. 3.3.3 and Table 3.3): ranges of Vg and Vv, and the
  // track change from `current_track_rad` bounded by the turn rate over dt_s.
  ManoeuvreCommand limit(const ManoeuvreCommand& command, double current_track_rad, double dt_s) const;

 private:
  IntruderParams params_;
};

}  // namespace cafarm
