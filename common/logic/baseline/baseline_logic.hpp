#pragma once
// The baseline (reactive, geometric) collision avoidance logic of the thesis
// §3.6: the state machine of Figure 3.18 with the guards of Table 3.6, conflict
// detection of §3.6.1, resolution of §3.6.2 and the conflict monitor / picture
// of §3.6.3.
//
// Figure 3.18 is missing from the thesis text; from the prose and Table 3.6:
//
//   ConflictDetection --Conflict Detected--> ConflictResolution
//   ConflictResolution --Beyond FOR--> EstimatedConflictResolution
//   EstimatedConflictResolution --Back into FOR--> ConflictResolution
//   ConflictResolution / EstimatedConflictResolution --Conflict Resolved--> ConflictClearance
//   ConflictClearance --Conflict Detected--> ConflictResolution (or Estimated..., track invalid)
//   ConflictClearance --Clear of Conflict--> ConflictDetection
//
// Guards (Table 3.6), evaluated on the intruder estimate of the conflict
// picture (the track when valid, else the last valid track extrapolated linearly):
//   Conflict Detected: eq. 3.6.10 inside the trigger zone eq. 3.6.11.
//   Conflict Resolved: no detected conflict, range rate > 0 and range > clear_range_m.
//   Clear of Conflict: Conflict Resolved has held for clear_confirm_time_s.
//   Beyond FOR / Back into FOR: the tracker output turns invalid / valid.
//
// Inputs (LogicInput): host navigation state (position, inertial velocity
// @frame N), the track (valid when New_Track or Updated_Track, optionally
// Predicted_Track), the nominal command. In ConflictDetection with no valid
// track nothing can be detected and the nominal command is returned.
// Outputs (LogicOutput):
//   ConflictDetection:                the nominal command;
//   ConflictResolution / Estimated:   the resolution command (resolve(), §3.6.2);
//   ConflictClearance:                the last resolution command ("last cleared velocity").
// alert is true in ConflictResolution / EstimatedConflictResolution; resolving
// (the conflict window k_cd..k_cc of eq. 4.3.1) in every mode but
// ConflictDetection; all_cleared when no window is open.
//
// The logic is stepped only at its updates (every update_period_s()).
#include <vector>

#include "logic/baseline/baseline_params.hpp"
#include "logic/baseline/resolution.hpp"
#include "logic/logic.hpp"

namespace cafarm {

// One sample of the conflict picture (Figure 3.21), in the conflict frame C:
// geographic (N-E-D) axes with the origin at the host position where the
// conflict was first detected.
struct ConflictPictureSample {
  double time_s = 0.0;
  Vec3 host_position_m = Vec3::Zero();      // @frame C
  Vec3 intruder_position_m = Vec3::Zero();  // @frame C (tracked or extrapolated)
  bool intruder_extrapolated = false;       // no valid tracker output: linear extrapolation
};

struct ConflictPicture {
  bool active = false;                // a conflict window is open
  double opened_s = 0.0;              // time of the detection that opened it
  Vec3 origin_m = Vec3::Zero();       // origin of C @frame N
  std::vector<ConflictPictureSample> history;  // only with BaselineParams::record_conflict_picture
};

// Everything the logic remembers between updates.
struct BaselineState {
  LogicMode mode = LogicMode::conflict_detection;
  int conflicts_detected = 0;  // N_con
  // Last valid tracker output, for linear extrapolation while the track is invalid.
  bool has_last_valid_track = false;
  double last_valid_time_s = 0.0;
  Vec3 last_valid_position_m = Vec3::Zero();
  Vec3 last_valid_velocity_mps = Vec3::Zero();
  // The "last cleared velocity": the last resolution command issued.
  ManoeuvreCommand last_resolution_command;
  ResolutionKind last_resolution_kind = ResolutionKind::none_needed;
  // Time since which "Conflict Resolved" has held continuously (ConflictClearance).
  bool resolved_holding = false;
  double resolved_since_s = 0.0;
  ConflictPicture picture;
};

// The intruder state the logic works with at one update.
struct IntruderEstimate {
  bool available = false;
  bool extrapolated = false;  // from the last valid track, not the current one
  double age_s = 0.0;         // extrapolated: time since that track
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_mps = Vec3::Zero();
};

// Whether the tracker output counts as valid (Table 3.6 "Beyond FOR").
bool track_valid(const Track& track, const BaselineParams& params);

// The error of an estimate extrapolated for age_s: a velocity error over the
// age plus an unpredicted acceleration over at most accel_time_max_s,
//   rate * age + accel * min(age, accel_time_max)^2 / 2  [m].
double extrapolation_error_m(double rate_mps, double accel_mps2, double accel_time_max_s, double age_s);
// The same with BaselineParams::extrapolation_error_* (0 with the thesis's values).
double extrapolation_error_m(const BaselineParams& params, double age_s);

// The intruder of the conflict picture (§3.6.3, Figure 3.21): the track when
// valid, else, while a conflict is open, the last valid track (kept in `state`)
// extrapolated linearly to input.time_s; not available otherwise.
IntruderEstimate conflict_picture_estimate(const BaselineParams& params, const BaselineState& state,
                                           const LogicInput& input);

struct BaselineStep {
  BaselineState state;
  LogicOutput output;
};

// One update of the logic: (state, input) -> (next state, output).
BaselineStep baseline_step(const BaselineParams& params, const BaselineState& state, const LogicInput& input);

class BaselineLogic : public CollisionAvoidanceLogic {
 public:
  // Throws std::invalid_argument when params.validate() reports errors.
  explicit BaselineLogic(const BaselineParams& params);
  double update_period_s() const override { return params_.update_period_s(); }
  LogicOutput update(const LogicInput& input) override;

  const BaselineParams& params() const { return params_; }
  const BaselineState& state() const { return state_; }

 private:
  BaselineParams params_;
  BaselineState state_;
};

}  // namespace cafarm
