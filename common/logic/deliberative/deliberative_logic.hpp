#pragma once
// The deliberative (trajectory-planning) collision avoidance logic of the
// thesis Chapter 6 (Figure 6.1b): the baseline's conflict detection and state
// machine (Figure 3.18, §6.1, baseline_step()) with the geometric resolution
// replaced by the three layers of §6.2:
//   Trajectory Planner  (trajectory_planner.hpp)  plans from the projected state;
//   Trajectory Manager  (trajectory_manager.hpp)  keeps, shifts, assesses and selects the plan;
//   Trajectory Tracker  (trajectory_tracker.hpp)  flies the execution trajectory.
//
// Timing. update() is called every tracker period (update_period_s(), 0.1 s
// by default). Every tracker_steps_per_plan()-th update (the first one
// included) is a planning update: the state machine steps (at the planning
// rate, 2 Hz, as the thesis's "Deliberative (2Hz)") and, while resolving, the
// manager updates the plan and the planner is asked for the next resolution
// trajectory from the state projected one planning period ahead; its answer
// is used at the next planning update (the 0.5 s response time of §6.2.1).
// Every update runs the tracker while resolving. With the +detect10 extra
// (Improvements::fast_detection) the state machine steps at every update;
// a conflict opened between planning updates makes that update a planning
// update and restarts the planning cadence from it.
//
// Inputs (LogicInput): host navigation (position, inertial velocity @frame N),
// the track, the nominal command. Outputs (LogicOutput), by state-machine mode:
//   ConflictDetection:                the nominal command of this update;
//   ConflictResolution / Estimated:   the tracker's command on the execution trajectory;
//   ConflictClearance:                the last resolution command (held, as the
//                                     baseline holds its "last cleared velocity").
// mode / alert / resolving / conflicts / intruder estimate: from the last
// state-machine step (they change at planning updates only).
// At the update that opens a conflict no plan exists yet: the memory is
// initialised with a straight line (Figure 6.5; InitialPlan), flown until
// the first resolution trajectory is usable. An infeasible planner answer is
// assessed like any other (§6.4.1: no separate emergency strategy).
#include <deque>
#include <memory>
#include <utility>

#include "logic/baseline/baseline_logic.hpp"
#include "logic/deliberative/deliberative_params.hpp"
#include "logic/deliberative/fallback.hpp"
#include "logic/deliberative/trajectory_manager.hpp"
#include "logic/deliberative/trajectory_planner.hpp"
#include "logic/deliberative/trajectory_tracker.hpp"
#include "logic/logic.hpp"

namespace cafarm {

// Counters of one run, for measurements (not part of any result).
struct DeliberativeCounters {
  int planner_calls = 0;
  int planner_feasible = 0;
  long planner_evaluations = 0;
  int fresh_selected = 0;      // the new resolution trajectory won the selection
  int previous_selected = 0;   // the shifted previous plan won
  int reactive_selected = 0;   // the baseline's resolution won (improved logic)
  int fallback_selected = 0;   // no candidate was safe: the fallback chose (improved logic)
};

// What the logic flies while resolving.
enum class Flown : std::uint8_t {
  plan = 0,      // the selected plan, through the Trajectory Tracker (always, in the thesis's logic)
  reactive = 1,  // the baseline's resolution, recomputed at every update (improved logic)
  command = 2,   // a fallback manoeuvre command, held until the next planning update (improved logic)
};

struct DeliberativeState {
  BaselineState machine;       // Figure 3.18
  LogicOutput machine_output;  // of the last planning update
  long updates = 0;            // tracker updates so far
  long next_planning_update = 0;  // the update number of the next planning update
  bool plan_active = false;    // a resolution plan is in memory (a conflict is being resolved)
  ResolutionPlan plan;         // the selected resolution plan (Figure 6.5 "Memory Store")
  bool has_pending = false;    // a resolution trajectory planned at the previous planning update
  ResolutionPlan pending;
  RouteState route;            // the host's nominal route, fixed when the conflict opened
  TrackerState tracker;
  // Host acceleration from the navigation velocities of consecutive updates
  // (HostNavigation carries none); zero until two updates have been seen.
  bool has_previous_velocity = false;
  double previous_time_s = 0.0;
  Vec3 previous_velocity_mps = Vec3::Zero();
  Vec3 host_acceleration_mps2 = Vec3::Zero();
  ManoeuvreCommand last_resolution_command;
  // Improved logic (Improvements):
  Flown flown = Flown::plan;     // what is flown while resolving
  ManoeuvreCommand held_command; // with Flown::command
  ResolutionPlan last_planner_plan;  // the latest planner answer: the warm start while the resolution is flown
  double conflict_opened_s = 0.0;  // planning update that opened the plan (volume growth offset)
  int sense = 0;                 // PlanAssessment::sense of the selected plan (hysteresis)
  // Track velocities of the last accel_window_s (time, velocity), for the acceleration estimate.
  std::deque<std::pair<double, Vec3>> track_velocities;
  Vec3 track_position_sigma_m = Vec3::Zero();    // the latest valid track's reported accuracy
  Vec3 track_velocity_sigma_mps = Vec3::Zero();
  // "+blind" (Improvements::track_loss_clearance): the last Predicted_Track
  // sample, and whether the state machine's intruder is an extrapolation.
  bool seen_predicted_track = false;
  double last_predicted_track_s = 0.0;
  bool intruder_extrapolated = false;
  // The last planning update that selected what to fly (for traces, last_plan()).
  bool selected_at_last_update = false;
  double host_at_selection_time_s = 0.0;
  HostNavigation host_at_selection;
  EstimatedIntruder intruder_at_selection;
  DeliberativeCounters counters;
};

class DeliberativeLogic : public CollisionAvoidanceLogic {
 public:
  // Throws std::invalid_argument when params.validate() reports errors.
  explicit DeliberativeLogic(const DeliberativeParams& params);
  double update_period_s() const override { return params_.tracker.period_s(); }
  LogicOutput update(const LogicInput& input) override;
  // The plan flown from the last planning update, sampled every 1 s over one
  // planning horizon, with the protected volume the Assessor judged it with.
  bool last_plan(PlanSnapshot& out) const override;

  const DeliberativeParams& params() const { return params_; }
  const DeliberativeState& state() const { return state_; }

 private:
  void measure_acceleration(const LogicInput& input);
  void open_plan(const LogicInput& input, const LogicOutput& machine);
  void update_plan(const LogicInput& input, const LogicOutput& machine, const EstimatedIntruder& intruder);
  void update_plan_improved(const LogicInput& input, const LogicOutput& machine, const EstimatedIntruder& intruder);
  // Improvements::fallback (no candidate was safe): the manoeuvre command of
  // the largest predicted NMAC-normalised miss is flown (fallback.hpp).
  void fallback_select(const LogicInput& input, const LogicOutput& machine, const EstimatedIntruder& intruder);
  void fly_plan(ResolutionPlan plan);
  // Flies the baseline's resolution (Flown::reactive) or holds `command` (Flown::command).
  void fly_command(const LogicInput& input, Flown how, const ManoeuvreCommand& command);
  void request_plan(const EstimatedIntruder& intruder);
  ManoeuvreCommand track(const LogicInput& input);
  // The command of the current update, by what is flown.
  ManoeuvreCommand resolution_command(const LogicInput& input);
  // "+blind": the track as the state machine sees it (a re-acquired track
  // that has not settled counts as beyond the FOR; the raw track otherwise),
  // and the baseline parameters with the extrapolation's error (only called with +blind).
  LogicInput machine_input(const LogicInput& input);
  BaselineParams machine_params() const;
  // "+blind": the extrapolated intruder's position error at now_s [m]
  // (horizontal, vertical); zero while the track is valid or without +blind.
  std::pair<double, double> extrapolation_margins_m(double now_s) const;
  // The planner parameters of this update: the error-budget volume when on.
  planner::PlannerParams planner_params_now(double now_s) const;
  // The intruder estimate of the machine's output, with the acceleration estimate when on.
  EstimatedIntruder intruder_estimate(const LogicOutput& machine) const;
  bool improved_selection() const {
    const Improvements& i = params_.improvements;
    return i.reactive_candidate || i.sense_hysteresis || i.fallback;
  }
  double assess_dt_s() const { return params_.improvements.dense_check ? 0.1 : 0.5; }

  DeliberativeParams params_;
  std::unique_ptr<planner::Solver> solver_;
  DeliberativeState state_;
};

}  // namespace cafarm
