#include "sim/encounter_run.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace cafarm {

namespace {

// Accumulates the feedback features of one detected conflict, from its
// detection step k_cd to its clearance step k_cc (eq. 4.3.1-4.3.4).
struct ConflictWindow {
  int steps = 0;           // k_cc - k_cd + 1
  int steps_in_for = 0;    // sum of delta_FOR
  int steps_estimated = 0; // steps with a track estimate
  std::array<double, 6> sum_squared_error{};
  std::array<double, 6> truth_min, truth_max;

  ConflictWindow() {
    truth_min.fill(std::numeric_limits<double>::infinity());
    truth_max.fill(-std::numeric_limits<double>::infinity());
  }

  // `estimate` is what the logic used: its track, or its extrapolation of the
  // conflict picture while the track is lost (§3.6.3).
  void add(const Track& track, const LogicOutput& estimate, const IntruderTruth& truth) {
    ++steps;
    if (track.in_field_of_regard) ++steps_in_for;
    const std::array<double, 6> x{truth.position_m.x(), truth.position_m.y(), truth.position_m.z(),
                                  truth.velocity_mps.x(), truth.velocity_mps.y(), truth.velocity_mps.z()};
    for (std::size_t i = 0; i < 6; ++i) {
      truth_min[i] = std::min(truth_min[i], x[i]);
      truth_max[i] = std::max(truth_max[i], x[i]);
    }
    // Without any estimate there is nothing to score; availability counts the gap.
    if (!estimate.has_intruder_estimate) return;
    ++steps_estimated;
    const Vec3& p = estimate.intruder_position_m;
    const Vec3& v = estimate.intruder_velocity_mps;
    const std::array<double, 6> e{p.x(), p.y(), p.z(), v.x(), v.y(), v.z()};
    for (std::size_t i = 0; i < 6; ++i) sum_squared_error[i] += (e[i] - x[i]) * (e[i] - x[i]);
  }
};

// lambda_ava and lambda_err over the conflicts of a run. The thesis writes
// both as sums over the conflicts (eq. 4.3.1, 4.3.3); an index "of one when
// feedback is always available" needs the mean over conflicts, which is what
// is computed here (docs/assumptions/evaluation.md).
void summarise_feedback(const std::vector<ConflictWindow>& windows, RunSummary& summary) {
  if (windows.empty()) return;
  double availability = 0.0;
  for (const auto& w : windows) availability += static_cast<double>(w.steps_in_for) / w.steps;
  summary.feedback_availability = availability / static_cast<double>(windows.size());

  // The normalising span x_max - x_min of eq. 4.3.3 vanishes for a state that
  // stays constant over the conflict (a non-accelerating intruder's velocity);
  // it is floored at the tracker's sigma of that state (Table 3.5), the scale
  // on which an estimate is judged (docs/assumptions/evaluation.md).
  constexpr std::array<double, 6> span_floor{50.0 * units::ft, 50.0 * units::ft, 50.0 * units::ft,
                                             10.0 * units::ft_per_s, 10.0 * units::ft_per_s, 10.0 * units::ft_per_s};
  double nrmse_sum = 0.0;
  int states_scored = 0;
  for (std::size_t i = 0; i < 6; ++i) {
    double sum = 0.0;
    int n = 0;
    for (const auto& w : windows) {
      const double span = std::max(w.truth_max[i] - w.truth_min[i], span_floor[i]);
      if (w.steps_estimated == 0) continue;
      sum += std::sqrt(w.sum_squared_error[i] / w.steps_estimated) / span;
      ++n;
    }
    if (n > 0) {
      nrmse_sum += sum / n;
      ++states_scored;
    }
  }
  summary.feedback_error = states_scored > 0 ? nrmse_sum / states_scored : 0.0;
}

}  // namespace

RunSummary run_encounter(const Encounter& encounter, const RunModels& models, CollisionAvoidanceLogic* logic,
                         RunStreams streams, double step_s, RunTrace* trace,
                         NominalCommandCache* commands) {
  const NominalTrajectory& host_nominal = encounter.host_nominal;
  const NominalTrajectory& intruder_nominal = encounter.intruder_nominal;
  const double end_s = host_nominal.duration_s();
  const long steps = std::lround(end_s / step_s);
  if (std::abs(steps * step_s - end_s) > 1e-9) throw std::invalid_argument("step_s must divide the encounter window");

  long update_every = 1;
  if (logic != nullptr) {
    update_every = std::lround(logic->update_period_s() / step_s);
    if (update_every < 1 || std::abs(update_every * step_s - logic->update_period_s()) > 1e-9)
      throw std::invalid_argument("the logic's update period must be a multiple of step_s");
    if (models.surveillance == nullptr) throw std::invalid_argument("an equipped run needs a surveillance model");
  }

  HostState host = models.host.trim(host_nominal.position_m.front(), nominal_command(host_nominal, 0.0));
  IntruderState intruder = models.intruder.init(intruder_nominal.position_m.front(), nominal_command(intruder_nominal, 0.0));
  SurveillanceModel::State tracker;
  if (models.surveillance != nullptr) tracker = models.surveillance->initial_state();

  // Nominal commands: read back from the cache when it holds this grid,
  // otherwise computed (and stored when a cache is given).
  const bool use_cache = commands != nullptr && commands->filled && commands->step_s == step_s &&
                         commands->host.size() == static_cast<std::size_t>(steps + 1) &&
                         commands->intruder.size() == static_cast<std::size_t>(steps);
  const bool fill_cache = commands != nullptr && !use_cache;
  if (fill_cache) {
    commands->filled = false;
    commands->step_s = step_s;
    commands->host.resize(static_cast<std::size_t>(steps + 1));
    commands->intruder.resize(static_cast<std::size_t>(steps));
  }
  NominalCommandMemo host_memo, intruder_memo;
  auto host_command_at = [&](long k, double t) {
    if (use_cache) return commands->host[static_cast<std::size_t>(k)];
    const ManoeuvreCommand c = nominal_command(host_nominal, t, host_memo);
    if (fill_cache) commands->host[static_cast<std::size_t>(k)] = c;
    return c;
  };
  auto intruder_command_at = [&](long k, double t_next) {
    if (use_cache) return commands->intruder[static_cast<std::size_t>(k)];
    const ManoeuvreCommand c = nominal_command(intruder_nominal, t_next, intruder_memo);
    if (fill_cache) commands->intruder[static_cast<std::size_t>(k)] = c;
    return c;
  };

  const NmacVolume nmac_volume;
  RunSummary summary;
  summary.min_horizontal_m = std::numeric_limits<double>::infinity();
  LogicOutput decision;  // held between logic updates
  std::vector<ConflictWindow> windows;
  bool was_resolving = false;

  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * step_s;
    const ManoeuvreCommand host_nominal_command = host_command_at(k, t);
    // The full navigation solution is needed only by the logic and the trace;
    // the separation needs just the position, which navigation() copies as is.
    const bool needs_nav = logic != nullptr || trace != nullptr;
    const HostNavigation nav = needs_nav ? models.host.navigation(host) : HostNavigation{};
    const IntruderTruth truth = models.intruder.truth(intruder);

    // Separation and NMAC (§4.2.1), at every step.
    const Vec3 relative = truth.position_m - host.position_m;
    const double horizontal = std::hypot(relative.x(), relative.y());
    const double vertical = std::abs(relative.z());
    if (horizontal < summary.min_horizontal_m) {
      summary.min_horizontal_m = horizontal;
      summary.min_vertical_m = vertical;
    }
    if (horizontal < nmac_volume.horizontal_m && vertical < nmac_volume.vertical_m) summary.nmac = true;

    ManoeuvreCommand host_command = host_nominal_command;
    if (logic != nullptr) {
      // Surveillance and tracking (§3.5): measurements at the simulation rate.
      const Track track = models.surveillance->step(tracker, nav, truth, *streams.surveillance_noise, t, step_s);
      // The logic (§3.6) decides at its own update rate; its command is held.
      if (k % update_every == 0) {
        decision = logic->update(LogicInput{t, nav, track, host_nominal_command});
        if (trace != nullptr) {
          PlanSnapshot plan;
          if (logic->last_plan(plan)) trace->plans.push_back(std::move(plan));
        }
        if (decision.alert && !summary.alert) {
          summary.alert = true;
          summary.first_alert_s = t;
          summary.host_at_first_alert = nav;
          summary.intruder_at_first_alert = truth;
        }
      }
      // While the logic only detects, the host flies the live nominal command
      // (the logic overrides nothing), whatever the logic's update rate: a run
      // without alert then flies exactly the unequipped trajectory, as the
      // outcome classification of Table 4.1 assumes (job.hpp). Held between
      // updates is only what the logic commands.
      host_command = decision.mode == LogicMode::conflict_detection ? host_nominal_command : decision.command;
      // Feedback features over the steps where a conflict is being resolved (§4.3.1).
      if (decision.resolving) {
        if (!was_resolving) windows.emplace_back();
        windows.back().add(track, decision, truth);
      }
      was_resolving = decision.resolving;
      if (trace != nullptr)
        trace->steps.push_back(RunSample{t, nav, truth, track, decision, host_nominal_command, host_command});
    } else if (trace != nullptr) {
      trace->steps.push_back(RunSample{t, nav, truth, Track{}, LogicOutput{host_nominal_command}, host_nominal_command,
                                       host_nominal_command});
    }
    if (k == steps) break;

    // Aircraft (§3.3, §3.4) fly the commands over the step.
    models.host.step(host, host_command, step_s);
    // The intruder model takes the command due at the end of the step, so that
    // it lands on the nominal trajectory's next sample (intruder.hpp).
    models.intruder.step(intruder, intruder_command_at(k, t + step_s), streams.intruder_disturbance, step_s);
  }
  if (fill_cache) commands->filled = true;

  summary.conflicts = decision.conflicts_detected;
  summary.clear_of_conflict = decision.all_cleared;
  summarise_feedback(windows, summary);
  return summary;
}

}  // namespace cafarm
