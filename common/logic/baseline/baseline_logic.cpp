#include "logic/baseline/baseline_logic.hpp"
#include "core/validation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "logic/cpa.hpp"

namespace cafarm {

bool track_valid(const Track& track, const BaselineParams& params) {
  switch (track.status) {
    case TrackStatus::new_track:
    case TrackStatus::updated_track: return true;
    case TrackStatus::predicted_track: return params.predicted_track_valid;
    case TrackStatus::no_track: return false;
  }
  return false;
}

namespace {

// Clock comparisons on times built from k * period.
constexpr double kTimeEps = 1e-9;

bool conflict_resolved(const CpaGeometry& g, const BaselineParams& p, const IntruderEstimate& est) {
  // Table 3.6 "Conflict Resolved"; on an extrapolated estimate the thresholds
  // widen by the extrapolation's error (zero as printed).
  const double widen = est.extrapolated ? extrapolation_error_m(p, est.age_s) : 0.0;
  if (widen <= 0.0)
    return !conflict_detected(g, p.detection) && g.range_rate_mps > 0.0 && g.range_m > p.clear_range_m;
  ConflictDetectionParams wide = p.detection;
  wide.distance_threshold_m += widen;
  return !conflict_detected(g, wide) && g.range_rate_mps > 0.0 && g.range_m > p.clear_range_m + widen;
}

void open_conflict(BaselineState& s, const LogicInput& in) {
  s.conflicts_detected += 1;
  s.resolved_holding = false;
  s.picture.active = true;
  s.picture.opened_s = in.time_s;
  s.picture.origin_m = in.host.position_m;
  s.picture.history.clear();
}

}  // namespace

double extrapolation_error_m(double rate_mps, double accel_mps2, double accel_time_max_s, double age_s) {
  const double t_accel = std::min(age_s, accel_time_max_s);
  return rate_mps * age_s + 0.5 * accel_mps2 * t_accel * t_accel;
}

double extrapolation_error_m(const BaselineParams& params, double age_s) {
  return extrapolation_error_m(params.extrapolation_error_rate_mps, params.extrapolation_error_accel_mps2,
                               params.extrapolation_error_accel_time_max_s, age_s);
}

IntruderEstimate conflict_picture_estimate(const BaselineParams& params, const BaselineState& state,
                                           const LogicInput& input) {
  if (track_valid(input.track, params)) {
    return {.available = true, .extrapolated = false, .position_m = input.track.position_m,
            .velocity_mps = input.track.velocity_mps};
  }
  if (state.has_last_valid_track && state.mode != LogicMode::conflict_detection) {
    return {.available = true, .extrapolated = true, .age_s = input.time_s - state.last_valid_time_s,
            .position_m = state.last_valid_position_m +
                          (input.time_s - state.last_valid_time_s) * state.last_valid_velocity_mps,
            .velocity_mps = state.last_valid_velocity_mps};
  }
  return {};
}

BaselineStep baseline_step(const BaselineParams& params, const BaselineState& state, const LogicInput& input) {
  BaselineStep step{state, LogicOutput{}};
  BaselineState& s = step.state;
  LogicOutput& out = step.output;
  const double t = input.time_s;
  const Vec3& p_a = input.host.position_m;
  const Vec3& v_a = input.host.velocity_mps;
  const double host_track = std::atan2(v_a.y(), v_a.x());

  // Conflict picture: the intruder is the track when valid, else the last
  // valid track extrapolated linearly (§3.6.3, Figure 3.21).
  const bool valid = track_valid(input.track, params);
  if (valid) {
    s.has_last_valid_track = true;
    s.last_valid_time_s = t;
    s.last_valid_position_m = input.track.position_m;
    s.last_valid_velocity_mps = input.track.velocity_mps;
  }
  const IntruderEstimate est = conflict_picture_estimate(params, s, input);

  auto geometry = [&] { return cpa_geometry(p_a, v_a, est.position_m, est.velocity_mps); };
  auto resolution_command = [&] {
    const ResolutionResult rr = resolve(est.position_m - p_a, v_a, est.velocity_mps, params);
    s.last_resolution_command = command_from_velocity(rr.velocity_mps, host_track);
    s.last_resolution_kind = rr.kind;
    return s.last_resolution_command;
  };
  // While "Conflict Resolved" holds, hold the last resolution; once it has held
  // for the confirmation time, the conflict is clear (Table 3.6, CoC).
  auto hold_or_clear = [&] {
    if (t - s.resolved_since_s >= params.clear_confirm_time_s - kTimeEps) {
      s.mode = LogicMode::conflict_detection;
      s.resolved_holding = false;
      s.picture.active = false;
      return input.nominal;
    }
    return s.last_resolution_command;
  };

  ManoeuvreCommand command = input.nominal;
  switch (s.mode) {
    case LogicMode::conflict_detection: {
      // Nothing can be detected without a valid tracker output.
      if (valid && conflict_detected(geometry(), params.detection)) {
        open_conflict(s, input);
        s.mode = LogicMode::conflict_resolution;
        command = resolution_command();
      }
      break;
    }
    case LogicMode::conflict_resolution:
    case LogicMode::estimated_conflict_resolution: {
      // Beyond FOR / Back into FOR.
      s.mode = valid ? LogicMode::conflict_resolution : LogicMode::estimated_conflict_resolution;
      if (!est.available) {  // cannot happen once a window is open; keep the last command
        command = s.last_resolution_command;
        break;
      }
      if (conflict_resolved(geometry(), params, est)) {
        s.mode = LogicMode::conflict_clearance;
        s.resolved_holding = true;
        s.resolved_since_s = t;
        command = hold_or_clear();  // clears at once with a zero confirmation time
      } else {
        command = resolution_command();
      }
      break;
    }
    case LogicMode::conflict_clearance: {
      if (!est.available) {
        command = s.last_resolution_command;
        break;
      }
      const CpaGeometry g = geometry();
      if (conflict_detected(g, params.detection)) {
        // The conflict conditions hold again: a new conflict (secondary
        // conflict, §4.3.1) or the same one, as configured.
        if (params.redetection_counts_as_new_conflict) {
          open_conflict(s, input);
        } else {
          s.resolved_holding = false;
        }
        s.mode = valid ? LogicMode::conflict_resolution : LogicMode::estimated_conflict_resolution;
        command = resolution_command();
      } else if (conflict_resolved(g, params, est)) {
        if (!s.resolved_holding) {
          s.resolved_holding = true;
          s.resolved_since_s = t;
        }
        command = hold_or_clear();
      } else {
        // Neither detected nor resolved (e.g. converging again but outside
        // the thresholds): keep the last cleared velocity, restart the clock.
        s.resolved_holding = false;
        command = s.last_resolution_command;
      }
      break;
    }
  }

  if (s.picture.active && params.record_conflict_picture && est.available) {
    s.picture.history.push_back(ConflictPictureSample{.time_s = t,
                                                      .host_position_m = p_a - s.picture.origin_m,
                                                      .intruder_position_m = est.position_m - s.picture.origin_m,
                                                      .intruder_extrapolated = est.extrapolated});
  }

  out.command = command;
  out.mode = s.mode;
  out.alert = s.mode == LogicMode::conflict_resolution || s.mode == LogicMode::estimated_conflict_resolution;
  out.resolving = s.mode != LogicMode::conflict_detection;
  out.conflicts_detected = s.conflicts_detected;
  out.all_cleared = s.mode == LogicMode::conflict_detection;
  out.has_intruder_estimate = est.available;
  out.intruder_position_m = est.position_m;
  out.intruder_velocity_mps = est.velocity_mps;
  return step;
}

BaselineLogic::BaselineLogic(const BaselineParams& params) : params_(params) {
  require_valid(params_.validate(), "baseline parameters");
}

LogicOutput BaselineLogic::update(const LogicInput& input) {
  BaselineStep step = baseline_step(params_, state_, input);
  state_ = std::move(step.state);
  return step.output;
}

}  // namespace cafarm
