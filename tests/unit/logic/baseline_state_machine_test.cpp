// Unit tests of the baseline's state machine (thesis Figure 3.18, Table 3.6)
// with scripted inputs: every transition and guard.
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "logic/baseline/baseline_logic.hpp"

namespace cafarm {
namespace {

using Mode = LogicMode;

// Host fixed at the origin flying north at 100 m/s; the intruder is scripted
// relative to it at each update. The logic only sees these numbers.
class StateMachine : public ::testing::Test {
 protected:
  StateMachine() {
    params = BaselineParams::cas(30.0, 500.0);
    params.clear_confirm_time_s = 1.0;
    params.record_conflict_picture = true;
    nominal = ManoeuvreCommand{.ground_speed_mps = 100.0, .track_rad = 0.0, .vertical_speed_mps = 0.0};
  }

  LogicOutput step(TrackStatus status, const Vec3& r, const Vec3& v_b) {
    LogicInput in;
    in.time_s = t;
    in.host.position_m = Vec3(0, 0, -3000);
    in.host.velocity_mps = Vec3(100, 0, 0);
    in.track.status = status;
    in.track.in_field_of_regard = status == TrackStatus::updated_track;
    in.track.position_m = in.host.position_m + r;
    in.track.velocity_mps = v_b;
    in.nominal = nominal;
    BaselineStep s = baseline_step(params, state, in);
    state = s.state;
    t += params.update_period_s();
    return s.output;
  }
  LogicOutput seen(const Vec3& r, const Vec3& v_b = Vec3(-100, 0, 0)) {
    return step(TrackStatus::updated_track, r, v_b);
  }
  LogicOutput lost(TrackStatus status = TrackStatus::predicted_track) {
    return step(status, Vec3(1e5, 1e5, 0), Vec3(0, 0, 0));  // garbage the logic must ignore
  }

  // Geometries (intruder relative to the host, intruder velocity south 100 m/s unless said).
  static Vec3 conflict() { return Vec3(5000, 30, 0); }     // t_cpa 25 s, d 30 m < 500 ft
  static Vec3 far_abeam() { return Vec3(5000, 3000, 0); }  // d 3000 m: no conflict
  static Vec3 passed() { return Vec3(-400, 30, 0); }       // behind, opening, r > 600 ft
  static Vec3 passed_close() { return Vec3(-150, 30, 0); } // behind, opening, r < 600 ft

  void enter_resolution() {
    ASSERT_EQ(seen(far_abeam()).mode, Mode::conflict_detection);
    const LogicOutput o = seen(conflict());
    ASSERT_EQ(o.mode, Mode::conflict_resolution);
  }

  BaselineParams params;
  BaselineState state;
  ManoeuvreCommand nominal;
  double t = 0.0;
};

TEST_F(StateMachine, NoTrackPassesTheNominalCommand) {
  const LogicOutput o = lost(TrackStatus::no_track);
  EXPECT_EQ(o.mode, Mode::conflict_detection);
  EXPECT_FALSE(o.alert);
  EXPECT_FALSE(o.resolving);
  EXPECT_TRUE(o.all_cleared);
  EXPECT_EQ(o.conflicts_detected, 0);
  EXPECT_FALSE(o.has_intruder_estimate);
  EXPECT_EQ(o.command.ground_speed_mps, nominal.ground_speed_mps);
  EXPECT_EQ(o.command.track_rad, nominal.track_rad);
}

TEST_F(StateMachine, NoConflictStaysInDetection) {
  for (int i = 0; i < 5; ++i) {
    const LogicOutput o = seen(far_abeam());
    EXPECT_EQ(o.mode, Mode::conflict_detection);
    EXPECT_FALSE(o.alert);
    EXPECT_TRUE(o.has_intruder_estimate);
    EXPECT_EQ(o.command.track_rad, nominal.track_rad);
  }
}

TEST_F(StateMachine, InvalidTrackCannotTriggerDetection) {
  // A coasting track on a collision course is not a valid tracker output.
  const LogicOutput o = step(TrackStatus::predicted_track, conflict(), Vec3(-100, 0, 0));
  EXPECT_EQ(o.mode, Mode::conflict_detection);
  EXPECT_FALSE(o.alert);
}

TEST_F(StateMachine, ConflictDetectedStartsResolution) {
  seen(far_abeam());
  const LogicOutput o = seen(conflict());
  EXPECT_EQ(o.mode, Mode::conflict_resolution);
  EXPECT_TRUE(o.alert);
  EXPECT_TRUE(o.resolving);
  EXPECT_FALSE(o.all_cleared);
  EXPECT_EQ(o.conflicts_detected, 1);
  EXPECT_EQ(state.last_resolution_kind, ResolutionKind::tangential);
  EXPECT_LT(o.command.track_rad, -0.01);  // the intruder is a little to the right: pass it on the left
  EXPECT_TRUE(state.picture.active);
  EXPECT_EQ(state.picture.origin_m, Vec3(0, 0, -3000));  // C at the host position of the detection
  ASSERT_EQ(state.picture.history.size(), 1u);            // the picture starts with the conflict window
  EXPECT_EQ(state.picture.history[0].host_position_m, Vec3::Zero());
  EXPECT_EQ(state.picture.history[0].intruder_position_m, conflict());
  EXPECT_FALSE(state.picture.history[0].intruder_extrapolated);
  EXPECT_EQ(o.intruder_position_m, Vec3(0, 0, -3000) + conflict());  // the estimate used: the track
}

TEST_F(StateMachine, TriggerZoneBlocksDetection) {
  params.detection.trigger_range_m = 4000.0;  // the conflict starts 5000 m away
  EXPECT_EQ(seen(conflict()).mode, Mode::conflict_detection);
  params.detection.trigger_range_m = 6000.0;
  params.detection.trigger_altitude_m = 100.0;
  EXPECT_EQ(seen(Vec3(5000, 30, -150), Vec3(-100, 0, 6)).mode, Mode::conflict_detection);  // 150 m above, descending
  params.detection.trigger_altitude_m = 200.0;
  EXPECT_EQ(seen(Vec3(5000, 30, -150), Vec3(-100, 0, 6)).mode, Mode::conflict_resolution);
}

TEST_F(StateMachine, BeyondAndBackIntoFieldOfRegard) {
  enter_resolution();
  const Vec3 last_p = Vec3(0, 0, -3000) + conflict();
  const Vec3 last_v(-100, 0, 0);
  LogicOutput o = lost(TrackStatus::predicted_track);  // Beyond FOR
  EXPECT_EQ(o.mode, Mode::estimated_conflict_resolution);
  EXPECT_TRUE(o.alert);
  ASSERT_TRUE(o.has_intruder_estimate);
  EXPECT_NEAR((o.intruder_position_m - (last_p + 0.1 * last_v)).norm(), 0.0, 1e-9);  // linear extrapolation
  EXPECT_EQ(o.intruder_velocity_mps, last_v);
  o = lost(TrackStatus::no_track);
  EXPECT_EQ(o.mode, Mode::estimated_conflict_resolution);
  EXPECT_NEAR((o.intruder_position_m - (last_p + 0.2 * last_v)).norm(), 0.0, 1e-9);
  ASSERT_GE(state.picture.history.size(), 3u);
  EXPECT_TRUE(state.picture.history.back().intruder_extrapolated);
  o = seen(conflict());  // Back into FOR
  EXPECT_EQ(o.mode, Mode::conflict_resolution);
  EXPECT_EQ(o.conflicts_detected, 1);  // the same conflict
  EXPECT_FALSE(state.picture.history.back().intruder_extrapolated);
}

TEST_F(StateMachine, PredictedTrackCanCountAsValid) {
  params.predicted_track_valid = true;
  enter_resolution();
  const LogicOutput o = step(TrackStatus::predicted_track, conflict(), Vec3(-100, 0, 0));
  EXPECT_EQ(o.mode, Mode::conflict_resolution);
}

TEST_F(StateMachine, ResolvedNeedsOpeningRangeRate) {
  enter_resolution();
  // Converging but missing by more than R_TH: no detected conflict, yet not resolved.
  const LogicOutput o = seen(far_abeam());
  EXPECT_EQ(o.mode, Mode::conflict_resolution);
  EXPECT_EQ(state.last_resolution_kind, ResolutionKind::none_needed);  // keeps the current velocity
}

TEST_F(StateMachine, ResolvedNeedsMinimumRange) {
  enter_resolution();
  LogicOutput o = seen(passed_close());  // opening but within 600 ft
  EXPECT_EQ(o.mode, Mode::conflict_resolution);
  EXPECT_EQ(state.last_resolution_kind, ResolutionKind::emergency);  // inside R'
  const ManoeuvreCommand last = o.command;
  o = seen(passed());  // opening beyond 600 ft: Conflict Resolved
  EXPECT_EQ(o.mode, Mode::conflict_clearance);
  EXPECT_FALSE(o.alert);
  EXPECT_TRUE(o.resolving);
  EXPECT_FALSE(o.all_cleared);
  // The last cleared velocity is held.
  EXPECT_EQ(o.command.track_rad, last.track_rad);
  EXPECT_EQ(o.command.ground_speed_mps, last.ground_speed_mps);
}

TEST_F(StateMachine, ClearOfConflictAfterConfirmationTime) {
  enter_resolution();
  const ManoeuvreCommand last = seen(conflict()).command;
  const double t_resolved = t;
  ASSERT_EQ(seen(passed()).mode, Mode::conflict_clearance);
  LogicOutput o;
  while (t < t_resolved + params.clear_confirm_time_s - 1e-6) {
    o = seen(passed());
    EXPECT_EQ(o.mode, Mode::conflict_clearance) << "t = " << t;
    EXPECT_EQ(o.command.track_rad, last.track_rad);
  }
  o = seen(passed());  // resolved for 1 s: Clear of Conflict
  EXPECT_EQ(o.mode, Mode::conflict_detection);
  EXPECT_TRUE(o.all_cleared);
  EXPECT_FALSE(o.resolving);
  EXPECT_EQ(o.conflicts_detected, 1);
  EXPECT_EQ(o.command.track_rad, nominal.track_rad);  // back to the nominal command
  EXPECT_FALSE(state.picture.active);
}

TEST_F(StateMachine, ClearanceClockRestartsWhenResolutionLapses) {
  enter_resolution();
  ASSERT_EQ(seen(passed()).mode, Mode::conflict_clearance);
  for (int i = 0; i < 5; ++i) ASSERT_EQ(seen(passed()).mode, Mode::conflict_clearance);
  // Converging again but no conflict: the guard lapses, the mode stays.
  ASSERT_EQ(seen(far_abeam()).mode, Mode::conflict_clearance);
  const double t_restart = t;
  while (t < t_restart + params.clear_confirm_time_s - 1e-6) {
    ASSERT_EQ(seen(passed()).mode, Mode::conflict_clearance) << "t = " << t;
  }
  EXPECT_EQ(seen(passed()).mode, Mode::conflict_detection);
}

TEST_F(StateMachine, ConflictAgainDuringClearanceIsASecondaryConflict) {
  enter_resolution();
  ASSERT_EQ(seen(passed()).mode, Mode::conflict_clearance);
  const LogicOutput o = seen(conflict());
  EXPECT_EQ(o.mode, Mode::conflict_resolution);
  EXPECT_TRUE(o.alert);
  EXPECT_EQ(o.conflicts_detected, 2);
}

TEST_F(StateMachine, ConflictAgainDuringClearanceCanCountAsTheSame) {
  params.redetection_counts_as_new_conflict = false;
  enter_resolution();
  ASSERT_EQ(seen(passed()).mode, Mode::conflict_clearance);
  const LogicOutput o = seen(conflict());
  EXPECT_EQ(o.mode, Mode::conflict_resolution);
  EXPECT_EQ(o.conflicts_detected, 1);
}

TEST_F(StateMachine, NewConflictAfterClearance) {
  params.clear_confirm_time_s = 0.0;  // Clear of Conflict with Conflict Resolved
  enter_resolution();
  EXPECT_EQ(seen(passed()).mode, Mode::conflict_detection);
  const LogicOutput o = seen(conflict());
  EXPECT_EQ(o.mode, Mode::conflict_resolution);
  EXPECT_EQ(o.conflicts_detected, 2);
}

TEST_F(StateMachine, EstimatedResolutionCanResolve) {
  enter_resolution();
  seen(Vec3(200, 30, 0));  // 200 m ahead, inside R': emergency, still converging
  ASSERT_EQ(state.mode, Mode::conflict_resolution);
  LogicOutput o = lost();
  EXPECT_EQ(o.mode, Mode::estimated_conflict_resolution);
  // Extrapolated at -100 m/s (the test keeps the host still), the intruder
  // passes and opens beyond 600 ft within a few seconds: resolved on the estimate.
  for (int i = 0; i < 60 && o.mode == Mode::estimated_conflict_resolution; ++i) o = lost();
  EXPECT_EQ(o.mode, Mode::conflict_clearance);
  ASSERT_TRUE(o.has_intruder_estimate);
  const Vec3 r = o.intruder_position_m - Vec3(0, 0, -3000);
  EXPECT_LT(r.x(), 0.0);                          // passed
  EXPECT_GT(r.norm(), 600.0 * units::ft);         // beyond the min range to clear
  EXPECT_LT(r.norm(), 600.0 * units::ft + 11.0);  // at the first update past the guard (10 m per update)
}

// Not in the thesis (the improved deliberative logic's "+blind"): on an
// extrapolated intruder the "Conflict Resolved" guard's clear range and
// distance threshold widen by rate * age + accel * min(age, cap)^2 / 2.
TEST_F(StateMachine, ExtrapolatedResolutionWaitsForTheWidenedRange) {
  EXPECT_DOUBLE_EQ(extrapolation_error_m(params, 7.0), 0.0);  // the thesis's values: no widening
  params.extrapolation_error_rate_mps = 5.0;
  params.extrapolation_error_accel_mps2 = 2.0;
  params.extrapolation_error_accel_time_max_s = 3.0;
  EXPECT_DOUBLE_EQ(extrapolation_error_m(params, 2.0), 5.0 * 2.0 + 0.5 * 2.0 * 4.0);
  EXPECT_DOUBLE_EQ(extrapolation_error_m(params, 7.0), 5.0 * 7.0 + 0.5 * 2.0 * 9.0);  // the acceleration capped at 3 s
  enter_resolution();
  seen(Vec3(200, 30, 0));
  const double last_valid_s = state.last_valid_time_s;
  LogicOutput o = lost();
  double age = 0.0;
  for (int i = 0; i < 100 && o.mode == Mode::estimated_conflict_resolution; ++i) {
    age = t - last_valid_s;  // the time of the next step
    o = lost();
  }
  ASSERT_EQ(o.mode, Mode::conflict_clearance);
  const double widened = 600.0 * units::ft + extrapolation_error_m(params, age);
  const double r = (o.intruder_position_m - Vec3(0, 0, -3000)).norm();
  EXPECT_GT(r, widened);
  EXPECT_LT(r, widened + 11.0);  // at the first update past the widened guard
  EXPECT_GT(r, 600.0 * units::ft + 30.0);  // later than the printed guard resolves (see above)
}

TEST(BaselineLogic, ClassWrapsTheStepAndValidates) {
  BaselineParams p = BaselineParams::cas(30.0, 500.0);
  p.update_rate_hz = 2.0;
  BaselineLogic logic(p);
  EXPECT_DOUBLE_EQ(logic.update_period_s(), 0.5);
  LogicInput in;
  in.host.velocity_mps = Vec3(100, 0, 0);
  in.track.status = TrackStatus::updated_track;
  in.track.position_m = Vec3(5000, 30, 0);
  in.track.velocity_mps = Vec3(-100, 0, 0);
  const LogicOutput o = logic.update(in);
  EXPECT_EQ(o.mode, LogicMode::conflict_resolution);
  EXPECT_EQ(logic.state().conflicts_detected, 1);
  p.bubble_radius_m = -1.0;
  EXPECT_THROW(BaselineLogic bad(p), std::invalid_argument);
}

}  // namespace
}  // namespace cafarm
