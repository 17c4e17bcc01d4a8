#include "logic/deliberative/deliberative_logic.hpp"

#include "core/validation.hpp"

namespace cafarm {

namespace {

bool resolving_mode(LogicMode m) {
  return m == LogicMode::conflict_resolution || m == LogicMode::estimated_conflict_resolution;
}

}  // namespace

DeliberativeLogic::DeliberativeLogic(const DeliberativeParams& params) : params_(params) {
  require_valid(params_.validate(), "deliberative logic parameters");
  solver_ = planner::make_solver(params_.solver);
}

void DeliberativeLogic::measure_acceleration(const LogicInput& input) {
  DeliberativeState& s = state_;
  const double dt = input.time_s - s.previous_time_s;
  if (s.has_previous_velocity && dt > 1e-9) {
    s.host_acceleration_mps2 = (input.host.velocity_mps - s.previous_velocity_mps) / dt;
  }
  s.has_previous_velocity = true;
  s.previous_time_s = input.time_s;
  s.previous_velocity_mps = input.host.velocity_mps;
}

void DeliberativeLogic::open_plan(const LogicInput& input, const LogicOutput& machine) {
  DeliberativeState& s = state_;
  // No plan yet: a straight line projected from the navigation state
  // (Figure 6.5), at the current velocity or the baseline's resolution velocity.
  const Vec3 velocity = params_.initial_plan == InitialPlan::baseline_resolution
                            ? ned_velocity(machine.command.ground_speed_mps, machine.command.track_rad,
                                           machine.command.vertical_speed_mps)
                            : input.host.velocity_mps;
  s.plan = straight_line_plan(input.time_s, input.host.position_m, velocity, params_.planner.horizon_s,
                              params_.trajectory_sample_s, s.host_acceleration_mps2);
  s.plan_active = true;
  s.has_pending = false;
  s.tracker = TrackerState{};
  // The route the planner returns to (L1): the nominal command from here.
  s.route.point_m = input.host.position_m;
  s.route.velocity_mps =
      ned_velocity(input.nominal.ground_speed_mps, input.nominal.track_rad, input.nominal.vertical_speed_mps);
  s.route.time_s = input.time_s;
}

void DeliberativeLogic::update_plan(const LogicInput& input, const EstimatedIntruder& intruder) {
  DeliberativeState& s = state_;
  // Plan Generator: both candidates shifted to now.
  const ResolutionPlan previous = shift_plan_to(s.plan, input.time_s);
  if (!s.has_pending) {
    s.plan = previous;
    return;
  }
  const ResolutionPlan fresh = shift_plan_to(s.pending, input.time_s);
  s.has_pending = false;
  // Plan Assessor and Plan Selector.
  const PlanAssessment a_prev = assess_plan(previous, input.time_s, input.host.position_m, intruder,
                                            params_.baseline.detection, params_.planner, params_.weights);
  const PlanAssessment a_fresh = assess_plan(fresh, input.time_s, input.host.position_m, intruder,
                                             params_.baseline.detection, params_.planner, params_.weights);
  if (select_plan(a_prev, a_fresh) == PlanChoice::fresh) {
    s.plan = fresh;
    ++s.counters.fresh_selected;
  } else {
    s.plan = previous;
    ++s.counters.previous_selected;
  }
}

void DeliberativeLogic::request_plan(const EstimatedIntruder& intruder) {
  DeliberativeState& s = state_;
  // A straight line kept from an earlier update projects with the latest acceleration.
  if (s.plan.source == PlanSource::straight_line) s.plan.host_acceleration_mps2 = s.host_acceleration_mps2;
  const ProjectedState projected = projected_state(s.plan, params_.planning_period_s(), intruder);
  s.pending = plan_resolution(*solver_, params_, projected, s.route, &s.plan);
  s.has_pending = true;
  ++s.counters.planner_calls;
  if (s.pending.answer->result.feasible()) ++s.counters.planner_feasible;
  s.counters.planner_evaluations += s.pending.answer->result.evaluations;
}

ManoeuvreCommand DeliberativeLogic::track(const LogicInput& input) {
  DeliberativeState& s = state_;
  TrackerStep step = tracker_step(params_.tracker, s.tracker, s.plan.reference, input.time_s, input.host);
  s.tracker = step.state;
  s.last_resolution_command = step.output.command;
  return step.output.command;
}

LogicOutput DeliberativeLogic::update(const LogicInput& input) {
  DeliberativeState& s = state_;
  const bool planning_update = s.updates % params_.tracker_steps_per_plan() == 0;
  ++s.updates;
  measure_acceleration(input);

  if (planning_update) {
    const int conflicts_before = s.machine.conflicts_detected;
    BaselineStep step = baseline_step(params_.baseline, s.machine, input);
    s.machine = std::move(step.state);
    s.machine_output = step.output;
    const LogicOutput& m = s.machine_output;
    if (resolving_mode(m.mode) && m.has_intruder_estimate) {
      const EstimatedIntruder intruder{m.intruder_position_m, m.intruder_velocity_mps};
      if (!s.plan_active || m.conflicts_detected != conflicts_before) {
        open_plan(input, m);
      } else {
        update_plan(input, intruder);
      }
      LogicOutput out = m;
      out.command = track(input);
      request_plan(intruder);  // usable at the next planning update
      return out;
    }
    if (!resolving_mode(m.mode)) s.has_pending = false;
    if (m.mode == LogicMode::conflict_detection) s.plan_active = false;
  }

  LogicOutput out = s.machine_output;
  switch (out.mode) {
    case LogicMode::conflict_detection: out.command = input.nominal; break;
    case LogicMode::conflict_clearance: out.command = s.last_resolution_command; break;
    case LogicMode::conflict_resolution:
    case LogicMode::estimated_conflict_resolution:
      out.command = s.plan_active ? track(input) : s.last_resolution_command;
      break;
  }
  return out;
}

}  // namespace cafarm
