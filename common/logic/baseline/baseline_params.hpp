#pragma once
// Parameters of the baseline (reactive, geometric) collision avoidance logic,
// thesis §3.6, Table 3.8 and Appendix B Table B.1. Every value the thesis
// leaves open is a named default here and a row of docs/assumptions/logic.md.
//
// Named presets follow Table 4.4: "CAS-<time threshold s>-<distance threshold ft>",
// e.g. CAS-30-500, with an optional update-rate suffix "@<rate>Hz"
// (CAS-30-500@2Hz; the default rate is 10 Hz, §6.3).
#include <string>
#include <vector>

#include "core/param_registry.hpp"
#include "core/units.hpp"
#include "logic/cpa.hpp"

namespace cafarm {

// Resolution limits (Table 3.8 "Conflict Resolution"; Table B.1 "for CR").
// A desired velocity outside them makes the logic fall back from the
// tangential to the constrained solution (§3.6.2).
struct ResolutionLimits {
  // Inertial speed |V_A^d| (3-D norm of the desired velocity) [m/s]:
  // Table 3.8 gives [151, 233] kt (Table B.1 rounds them to 77 / 119 m/s).
  double speed_min_mps = 151.0 * units::kt;
  double speed_max_mps = 233.0 * units::kt;
  // Vertical speed V_A,V^d = -V_A,D^d (positive up) [m/s]: +-1968 ft/min.
  double vertical_speed_min_mps = -1968.0 * units::ft_per_min;
  double vertical_speed_max_mps = 1968.0 * units::ft_per_min;
};

struct BaselineParams {
  // Conflict detection (eq. 3.6.10-3.6.11): t_TH, R_TH and the trigger zone.
  ConflictDetectionParams detection;
  // Update rate of the logic [Hz]: 10 Hz (§6.3 "Reactive (10Hz)") by default,
  // 2 Hz is the other configuration of Chapter 6.
  double update_rate_hz = 10.0;
  // R', the enlarged safety bubble of the resolution [m] (§3.6.2, Table 3.8: 2000 ft).
  double bubble_radius_m = 2000.0 * units::ft;
  ResolutionLimits limits;
  // Conflict monitor (Table 3.6, Table 3.8).
  // Min. range to clear a threat [m]: the "Conflict Resolved" guard needs r > this.
  double clear_range_m = 600.0 * units::ft;
  // Min. time to confirm a clear of conflict [s] (Table 3.8 leaves it blank):
  // the "Clear of Conflict" guard needs "Conflict Resolved" to hold this long.
  // 2 s: calibrated on E(lambda_ava) of §4.4.3 (docs/calibration.md); no
  // outcome count of Table 4.5 depends on it.
  double clear_confirm_time_s = 2.0;
  // Not in the thesis (0: Table 3.6 as printed; the improved deliberative
  // logic's "blind" extra sets them): "Conflict Resolved" on an extrapolated
  // intruder (the picture beyond the FOR, §3.6.3) needs the distance threshold
  // and the clear range widened by the extrapolation's error,
  //   rate * age + accel * min(age, accel_time_max)^2 / 2,
  // age = the time since the last valid track.
  double extrapolation_error_rate_mps = 0.0;
  double extrapolation_error_accel_mps2 = 0.0;
  double extrapolation_error_accel_time_max_s = 10.0;
  // Below this angle xi between r and V_AB [rad] (eq. 3.6.14) the tangential
  // solution is indeterminate (§3.6.2: "when xi is equal to zero") and the
  // constrained solution is used instead.
  double indeterminate_xi_rad = 1e-6;
  // Whether a track in Predicted_Track (coasting without valid measurements,
  // Figure 3.17) counts as a valid tracker output for the "Beyond FOR" /
  // "Back into FOR" guards. false: only New_Track / Updated_Track are valid,
  // so a coasting track sends the logic to EstimatedConflictResolution.
  bool predicted_track_valid = false;
  // Whether a conflict detected again in ConflictClearance (the previous one
  // was resolved but not yet cleared) counts as a new conflict in N_con (§4.3.1).
  bool redetection_counts_as_new_conflict = true;
  // Constrained solution: with two tangent headings needing the same turn
  // (to within 1e-9 rad), turn right (clockwise), as the rules of the air do head on.
  bool prefer_right_turn_on_tie = true;
  // Constrained solution when every heading at the kept speeds is in conflict:
  // headings sampled over the circle to pick the one with the largest miss distance.
  int fallback_heading_samples = 720;
  // Keep the host / intruder history of the conflict picture (Figure 3.21);
  // off by default (the farm does not need it; plots and tests do).
  bool record_conflict_picture = false;

  double update_period_s() const { return 1.0 / update_rate_hz; }

  // Empty when valid; otherwise one readable message per offending field:
  // the registry's ranges, then relation_errors().
  std::vector<std::string> validate() const;
  // The relations between fields that per-field ranges cannot say (speed_max > speed_min, ...).
  std::vector<std::string> relation_errors() const;

  // Table 4.4 preset: CAS-<time_threshold_s>-<distance_threshold_ft>, other
  // fields at their defaults (or taken from `base`).
  static BaselineParams cas(double time_threshold_s, double distance_threshold_ft);
  static BaselineParams cas(double time_threshold_s, double distance_threshold_ft, const BaselineParams& base);

  // Parses "CAS-<t s>-<d ft>" or "CAS-<t s>-<d ft>@<rate>Hz" (numbers: digits
  // with an optional decimal part, > 0). Fields the name does not set come
  // from `base`. Throws std::invalid_argument naming the allowed form for a
  // malformed name, and the offending field for an out-of-range value.
  static BaselineParams from_name(const std::string& name);
  static BaselineParams from_name(const std::string& name, const BaselineParams& base);
  // The canonical name of these parameters, e.g. "CAS-30-500" or "CAS-30-500@2Hz"
  // (the rate suffix only when the rate is not 10 Hz).
  std::string name() const;
};

// The declaration of every baseline parameter (key, unit, range, doc, thesis
// reference): the keys of a `kind = "baseline"` logic table (docs/parameters.md).
// record_conflict_picture is a diagnostic switch, not a model parameter.
const params::Registry<BaselineParams>& baseline_registry();

// True when `name` starts like a baseline name ("CAS-"), whether or not it is well formed.
bool looks_like_baseline_name(const std::string& name);
// The name is "CAS-<t>-<d>[@<rate>Hz]" (its numbers may still be out of range).
bool matches_baseline_name_form(const std::string& name);

}  // namespace cafarm
