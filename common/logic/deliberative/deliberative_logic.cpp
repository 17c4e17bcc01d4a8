#include "logic/deliberative/deliberative_logic.hpp"

#include "core/validation.hpp"

#include <algorithm>
#include <cmath>

namespace cafarm {

namespace {

bool resolving_mode(LogicMode m) {
  return m == LogicMode::conflict_resolution || m == LogicMode::estimated_conflict_resolution;
}

}  // namespace

DeliberativeLogic::DeliberativeLogic(const DeliberativeParams& params) : params_(params) {
  require_valid(params_.validate(), "deliberative logic parameters");
  params_.tracker.envelope_aware_integration = params_.improvements.host_envelope;
  solver_ = planner::make_solver(params_.solver);
}

EstimatedIntruder DeliberativeLogic::intruder_estimate(const LogicOutput& machine) const {
  EstimatedIntruder e{machine.intruder_position_m, machine.intruder_velocity_mps};
  const DeliberativeState& s = state_;
  const ErrorBudget& b = params_.error_budget;
  if (!params_.improvements.intruder_acceleration || s.track_velocities.size() < 2) return e;
  const auto& [t0, v0] = s.track_velocities.front();
  const auto& [t1, v1] = s.track_velocities.back();
  const double span = t1 - t0;
  if (span < b.accel_window_s - 1e-9) return e;
  const Vec3 raw = (v1 - v0) / span;
  // Soft threshold at the noise of a difference of two velocity estimates.
  for (int k = 0; k < 3; ++k) {
    const double noise = b.sigma_multiplier * std::sqrt(2.0) * s.track_velocity_sigma_mps[k] / span;
    const double magnitude = std::max(0.0, std::fabs(raw[k]) - noise);
    e.acceleration_mps2[k] = std::copysign(magnitude, raw[k]);
  }
  e.accel_time_max_s = b.accel_projection_max_s;
  return e;
}

LogicInput DeliberativeLogic::machine_input(const LogicInput& input) {
  DeliberativeState& s = state_;
  if (!params_.improvements.track_loss_clearance) return input;
  if (input.track.status == TrackStatus::predicted_track) {
    s.seen_predicted_track = true;
    s.last_predicted_track_s = input.time_s;
  }
  LogicInput seen = input;
  const bool window_open = s.machine.mode != LogicMode::conflict_detection;
  const bool settling = input.track.status == TrackStatus::updated_track && s.seen_predicted_track &&
                        input.time_s - s.last_predicted_track_s < params_.error_budget.reacquisition_settle_s - 1e-9;
  // Not a measurement the logic trusts yet: the picture extrapolates the last settled track.
  if (window_open && settling) seen.track.status = TrackStatus::no_track;
  return seen;
}

BaselineParams DeliberativeLogic::machine_params() const {
  BaselineParams b = params_.baseline;
  const ErrorBudget& e = params_.error_budget;
  b.extrapolation_error_rate_mps = e.sigma_multiplier * state_.track_velocity_sigma_mps.maxCoeff();
  b.extrapolation_error_accel_mps2 = e.intruder_vertical_accel_mps2;
  b.extrapolation_error_accel_time_max_s = e.accel_time_max_s;
  return b;
}

std::pair<double, double> DeliberativeLogic::extrapolation_margins_m(double now_s) const {
  const DeliberativeState& s = state_;
  if (!params_.improvements.track_loss_clearance || !s.intruder_extrapolated) return {0.0, 0.0};
  // The velocity error (k sigma_v per axis) over the extrapolation's age, and
  // the unpredicted acceleration (ErrorBudget, capped in time), as the state
  // machine's widened guard counts them (machine_params).
  const ErrorBudget& e = params_.error_budget;
  const double age = std::max(0.0, now_s - s.machine.last_valid_time_s);
  const Vec3& sv = s.track_velocity_sigma_mps;
  const double k = e.sigma_multiplier;
  auto error = [&](double sigma_mps) {
    return extrapolation_error_m(k * sigma_mps, e.intruder_vertical_accel_mps2, e.accel_time_max_s, age);
  };
  return {error(std::max(sv.x(), sv.y())), error(sv.z())};
}

planner::PlannerParams DeliberativeLogic::planner_params_now(double now_s) const {
  planner::PlannerParams p = params_.planner;
  // The planner extras: the host's flight-path rate, the volume between points.
  if (params_.improvements.planner_flight_path_rate)
    p.flight_path_rate_max_rad_s = params_.fallback.response.flight_path_rate_max_rad_s;
  if (params_.improvements.planner_between_points) p.obstacle_substeps = params_.between_points_substeps;
  if (!params_.improvements.error_budget_volume) return p;
  // The error budget (ErrorBudget): the track's reported accuracy, the
  // intruder's unpredicted vertical acceleration over the host's vertical
  // response lag, and the growth counted from the conflict's opening.
  const ErrorBudget& b = params_.error_budget;
  const DeliberativeState& s = state_;
  const double k = b.sigma_multiplier;
  const Vec3& sp = s.track_position_sigma_m;
  const Vec3& sv = s.track_velocity_sigma_mps;
  const auto [blind_h, blind_v] = extrapolation_margins_m(now_s);
  p.volume_margin_horizontal_m = k * std::max(sp.x(), sp.y()) + blind_h;
  p.volume_margin_vertical_m =
      k * sp.z() + 0.5 * b.intruder_vertical_accel_mps2 * b.host_vertical_lag_s * b.host_vertical_lag_s + blind_v;
  p.volume_margin_rate_mps = k * sv.maxCoeff();
  p.volume_growth_offset_s = std::clamp(now_s - s.conflict_opened_s, 0.0, b.growth_offset_max_s);
  p.volume_margin_vertical_accel_mps2 = b.intruder_vertical_accel_mps2;
  p.volume_margin_accel_time_max_s = b.accel_time_max_s;
  return p;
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
  s.conflict_opened_s = input.time_s;
  s.last_planner_plan = ResolutionPlan{};
  s.sense = 0;
  // Improved logic: the baseline's resolution is flown until a plan is judged better.
  s.flown = params_.improvements.reactive_candidate ? Flown::reactive : Flown::plan;
  // The route the planner returns to (L1): the nominal command from here.
  s.route.point_m = input.host.position_m;
  s.route.velocity_mps =
      ned_velocity(input.nominal.ground_speed_mps, input.nominal.track_rad, input.nominal.vertical_speed_mps);
  s.route.time_s = input.time_s;
}

void DeliberativeLogic::update_plan(const LogicInput& input, const LogicOutput& machine,
                                    const EstimatedIntruder& intruder) {
  if (improved_selection()) {
    update_plan_improved(input, machine, intruder);
    return;
  }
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
  const planner::PlannerParams volume = planner_params_now(input.time_s);
  const PlanAssessment a_prev = assess_plan(previous, input.time_s, input.host.position_m, intruder,
                                            params_.baseline.detection, volume, params_.weights, assess_dt_s());
  const PlanAssessment a_fresh = assess_plan(fresh, input.time_s, input.host.position_m, intruder,
                                             params_.baseline.detection, volume, params_.weights, assess_dt_s());
  if (select_plan(a_prev, a_fresh) == PlanChoice::fresh) {
    s.plan = fresh;
    ++s.counters.fresh_selected;
  } else {
    s.plan = previous;
    ++s.counters.previous_selected;
  }
}

void DeliberativeLogic::update_plan_improved(const LogicInput& input, const LogicOutput& machine,
                                             const EstimatedIntruder& intruder) {
  DeliberativeState& s = state_;
  const double now = input.time_s;
  // Plan Generator: the new resolution trajectory, the previous plan (unless
  // the baseline's resolution was being flown) and the baseline's resolution.
  std::vector<ResolutionPlan> plans;
  if (s.has_pending) plans.push_back(shift_plan_to(s.pending, now));
  if (s.flown == Flown::plan) plans.push_back(shift_plan_to(s.plan, now));
  if (params_.improvements.reactive_candidate) {
    // Judged on the host's predicted response to the command, not on the
    // commanded velocity (which the host reaches only seconds later).
    ResolutionPlan reactive;
    reactive.reference = predict_host_response(now, input.host, machine.command, params_.fallback.response,
                                               params_.planner.horizon_s, params_.trajectory_sample_s);
    reactive.execution_start_s = now;
    reactive.source = PlanSource::reactive;
    plans.push_back(std::move(reactive));
  }
  const bool had_pending = s.has_pending;
  s.has_pending = false;
  // Plan Assessor (the thesis's four criteria plus the route deviation and the sense).
  const planner::PlannerParams volume = planner_params_now(now);
  std::vector<PlanAssessment> assessed;
  for (const ResolutionPlan& plan : plans) {
    assessed.push_back(assess_plan(plan, now, input.host.position_m, intruder, params_.baseline.detection, volume,
                                   params_.weights, assess_dt_s(), &s.route));
  }
  bool any_safe = true;
  const std::size_t chosen = select_improved_plan(assessed, params_.weights, params_.error_budget.tracking_tolerance_m,
                                                  params_.improvements.sense_hysteresis, s.sense, &any_safe);
  if (!any_safe && params_.improvements.fallback) {
    ++s.counters.fallback_selected;
    fallback_select(input, machine, intruder);
    return;
  }
  s.sense = assessed[chosen].sense;
  if (plans[chosen].source == PlanSource::reactive) {
    ++s.counters.reactive_selected;
    fly_command(input, Flown::reactive, machine.command);
    return;
  }
  if (had_pending && chosen == 0) {
    ++s.counters.fresh_selected;
  } else {
    ++s.counters.previous_selected;
  }
  fly_plan(std::move(plans[chosen]));
}

void DeliberativeLogic::fly_plan(ResolutionPlan plan) {
  DeliberativeState& s = state_;
  if (s.flown != Flown::plan) s.tracker = TrackerState{};  // a new trajectory to track from here
  s.flown = Flown::plan;
  s.plan = std::move(plan);
}

void DeliberativeLogic::fly_command(const LogicInput& input, Flown how, const ManoeuvreCommand& command) {
  DeliberativeState& s = state_;
  s.flown = how;
  s.held_command = command;
  // What the next plan is projected from: the navigation state.
  s.plan = straight_line_plan(input.time_s, input.host.position_m, input.host.velocity_mps,
                              params_.planner.horizon_s, params_.trajectory_sample_s, s.host_acceleration_mps2);
}

void DeliberativeLogic::fallback_select(const LogicInput& input, const LogicOutput& machine,
                                        const EstimatedIntruder& intruder) {
  DeliberativeState& s = state_;
  const FallbackParams& f = params_.fallback;
  const double now = input.time_s;
  // The NMAC cylinder (R, H of eq. 5.2.9: 500 ft, 100 ft) widened by the track's reported error.
  const double k = params_.error_budget.sigma_multiplier;
  const Vec3& sp = s.track_position_sigma_m;
  const auto [blind_h, blind_v] = extrapolation_margins_m(now);
  const double radius = params_.planner.separation_horizontal_m + k * std::max(sp.x(), sp.y()) + blind_h;
  const double height = params_.planner.separation_vertical_m + k * sp.z() + blind_v;
  std::vector<ManoeuvreCommand> commands = fallback_commands(input.host, intruder, machine.command, f);
  // The command being held competes too, and keeps its place unless another
  // is better by the switch margin (no flip-flopping on a noisy estimate).
  const bool holding = s.flown == Flown::command;
  if (holding) commands.push_back(s.held_command);
  std::vector<double> scores;
  for (const ManoeuvreCommand& command : commands) {
    const PlannedTrajectory response = predict_host_response(now, input.host, command, f.response, f.horizon_s, f.dt_s);
    scores.push_back(nmac_normalised_miss(response, now, intruder, radius, height, f.horizon_s, f.dt_s));
  }
  std::size_t best_command = 0;
  for (std::size_t i = 1; i < scores.size(); ++i)
    if (scores[i] > scores[best_command]) best_command = i;
  if (holding && scores.back() >= scores[best_command] - f.switch_margin) best_command = scores.size() - 1;
  s.sense = 0;  // an escape: no side to keep
  fly_command(input, best_command == 0 ? Flown::reactive : Flown::command, commands[best_command]);
}

void DeliberativeLogic::request_plan(const EstimatedIntruder& intruder) {
  DeliberativeState& s = state_;
  // A straight line kept from an earlier update projects with the latest acceleration.
  if (s.plan.source == PlanSource::straight_line) s.plan.host_acceleration_mps2 = s.host_acceleration_mps2;
  const ProjectedState projected = projected_state(s.plan, params_.planning_period_s(), intruder);
  // While the baseline's resolution is flown there is no planner plan in memory: warm-start from the latest answer.
  const ResolutionPlan* warm =
      s.flown != Flown::plan && s.last_planner_plan.answer != nullptr ? &s.last_planner_plan : &s.plan;
  s.pending = plan_resolution(*solver_, params_, planner_params_now(projected.time_s), projected, s.route, warm);
  if (params_.improvements.reactive_candidate) s.last_planner_plan = s.pending;
  s.has_pending = true;
  ++s.counters.planner_calls;
  if (s.pending.answer->result.feasible()) ++s.counters.planner_feasible;
  s.counters.planner_evaluations += s.pending.answer->result.evaluations;
}

ManoeuvreCommand DeliberativeLogic::resolution_command(const LogicInput& input) {
  DeliberativeState& s = state_;
  if (s.flown == Flown::plan) return track(input);
  if (s.flown == Flown::command) {
    s.last_resolution_command = s.held_command;
    return s.held_command;
  }
  // The baseline's geometric resolution (§3.6.2) at every tracker update, on
  // the conflict picture's intruder (the track, or its extrapolation).
  const IntruderEstimate est = conflict_picture_estimate(params_.baseline, s.machine, input);
  if (!est.available) return s.last_resolution_command;
  const Vec3& v_a = input.host.velocity_mps;
  const ResolutionResult r = resolve(est.position_m - input.host.position_m, v_a, est.velocity_mps, params_.baseline);
  s.last_resolution_command = command_from_velocity(r.velocity_mps, std::atan2(v_a.y(), v_a.x()));
  return s.last_resolution_command;
}

ManoeuvreCommand DeliberativeLogic::track(const LogicInput& input) {
  DeliberativeState& s = state_;
  TrackerStep step = tracker_step(params_.tracker, s.tracker, s.plan.reference, input.time_s, input.host);
  s.tracker = step.state;
  s.last_resolution_command = step.output.command;
  return step.output.command;
}

bool DeliberativeLogic::last_plan(PlanSnapshot& out) const {
  const DeliberativeState& s = state_;
  if (!s.selected_at_last_update) return false;
  const double now = s.host_at_selection_time_s;
  const double horizon = params_.planner.horizon_s;
  constexpr double kSampleS = 1.0;
  out = PlanSnapshot{};
  out.time_s = now;
  PlannedTrajectory host_path;
  switch (s.flown) {
    case Flown::plan:
      out.flown = "plan";
      out.source = s.plan.source == PlanSource::planner ? "planner" : "straight_line";
      host_path = s.plan.reference;
      break;
    case Flown::reactive:
    case Flown::command:
      // What the host is predicted to fly on the held command (the response model of the fallback).
      out.flown = s.flown == Flown::reactive ? "reactive" : "command";
      host_path = predict_host_response(now, s.host_at_selection, s.held_command, params_.fallback.response, horizon,
                                        params_.fallback.dt_s);
      break;
  }
  const planner::PlannerParams volume = planner_params_now(now);
  for (double tau = 0.0; tau <= horizon + 1e-9; tau += kSampleS) {
    const planner::VolumeAxes axes = planner::protected_volume_axes(volume, tau);
    out.samples.push_back(PlanSnapshotSample{now + tau, host_path.at(now + tau).position_m,
                                             s.intruder_at_selection.position_at(tau), axes.horizontal_m,
                                             axes.vertical_m});
  }
  return true;
}

LogicOutput DeliberativeLogic::update(const LogicInput& raw_input) {
  DeliberativeState& s = state_;
  const LogicInput input = machine_input(raw_input);
  const long this_update = s.updates++;
  bool planning_update = this_update >= s.next_planning_update;
  if (planning_update) s.next_planning_update = this_update + params_.tracker_steps_per_plan();
  s.selected_at_last_update = false;
  measure_acceleration(input);
  if (track_valid(input.track, params_.baseline)) {
    s.track_position_sigma_m = input.track.position_sigma_m;
    s.track_velocity_sigma_mps = input.track.velocity_sigma_mps;
    if (params_.improvements.intruder_acceleration) {
      s.track_velocities.emplace_back(input.time_s, input.track.velocity_mps);
      // Keep one sample at least the window old.
      while (s.track_velocities.size() > 2 &&
             input.time_s - s.track_velocities[1].first >= params_.error_budget.accel_window_s - 1e-9) {
        s.track_velocities.pop_front();
      }
    }
  } else {
    s.track_velocities.clear();
  }

  // The state machine steps at planning updates (the thesis's logic), or at
  // every update with fast detection (Improvements::fast_detection).
  if (planning_update || params_.improvements.fast_detection) {
    const int conflicts_before = s.machine.conflicts_detected;
    // The thesis's parameters as they are (no copy), or with +blind's widened guard.
    BaselineStep step = params_.improvements.track_loss_clearance ? baseline_step(machine_params(), s.machine, input)
                                                                  : baseline_step(params_.baseline, s.machine, input);
    s.machine = std::move(step.state);
    s.machine_output = step.output;
    s.intruder_extrapolated = step.output.has_intruder_estimate && !track_valid(input.track, params_.baseline);
    const LogicOutput& m = s.machine_output;
    const bool opens = !s.plan_active || m.conflicts_detected != conflicts_before;
    if (resolving_mode(m.mode) && m.has_intruder_estimate && !planning_update && opens) {
      // A conflict opened between two planning updates: plan from here on.
      planning_update = true;
      s.next_planning_update = this_update + params_.tracker_steps_per_plan();
    }
    if (planning_update && resolving_mode(m.mode) && m.has_intruder_estimate) {
      const EstimatedIntruder intruder = intruder_estimate(m);
      if (opens) {
        open_plan(input, m);
        // The improved Selector (and its fallback) judges the first update too.
        if (improved_selection()) update_plan_improved(input, m, intruder);
      } else {
        update_plan(input, m, intruder);
      }
      LogicOutput out = m;
      out.command = resolution_command(input);
      s.selected_at_last_update = true;
      s.host_at_selection_time_s = input.time_s;
      s.host_at_selection = input.host;
      s.intruder_at_selection = intruder;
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
      out.command = s.plan_active ? resolution_command(input) : s.last_resolution_command;
      break;
  }
  return out;
}

}  // namespace cafarm
