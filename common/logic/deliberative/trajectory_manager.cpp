#include "logic/deliberative/trajectory_manager.hpp"

#include <algorithm>
#include <cmath>

namespace cafarm {

ResolutionPlan straight_line_plan(double now_s, const Vec3& position_m, const Vec3& velocity_mps,
                                  double duration_s, double dt_s, const Vec3& host_acceleration_mps2) {
  ResolutionPlan plan;
  plan.host_acceleration_mps2 = host_acceleration_mps2;
  plan.reference = PlannedTrajectory::straight_line(now_s, position_m, velocity_mps, duration_s, dt_s);
  plan.execution_start_s = now_s;
  plan.source = PlanSource::straight_line;
  return plan;
}

ResolutionPlan shift_plan_to(const ResolutionPlan& plan, double now_s) {
  ResolutionPlan shifted = plan;
  shifted.execution_start_s = now_s;
  return shifted;
}

ProjectedState projected_state(const ResolutionPlan& plan, double period_s, const EstimatedIntruder& intruder_now) {
  ProjectedState s;
  s.time_s = plan.execution_start_s + period_s;
  if (plan.source == PlanSource::straight_line) {
    const TrajectoryPoint now = plan.reference.at(plan.execution_start_s);
    const Vec3& a = plan.host_acceleration_mps2;
    s.host = TrajectoryPoint{s.time_s, now.position_m + period_s * now.velocity_mps + 0.5 * period_s * period_s * a,
                             now.velocity_mps + period_s * a, a};
  } else {
    s.host = plan.reference.at(s.time_s);
  }
  s.intruder.position_m = intruder_now.position_m + period_s * intruder_now.velocity_mps;
  s.intruder.velocity_mps = intruder_now.velocity_mps;
  return s;
}

PlanAssessment assess_plan(const ResolutionPlan& plan, double now_s, const Vec3& host_position_m,
                           const EstimatedIntruder& intruder, const ConflictDetectionParams& detection,
                           const planner::PlannerParams& planner_params, const AssessorWeights& weights,
                           double assess_dt_s, const RouteState* route) {
  PlanAssessment a;
  const TrajectoryPoint start = plan.reference.at(now_s);
  // Direct collision risk: eq. 3.6.10 on the plan's initial state.
  a.direct_collision =
      alert_condition(cpa_geometry(start.position_m, start.velocity_mps, intruder.position_m, intruder.velocity_mps),
                      detection);
  // Trajectory collision risk: max of the obstacle rows 1 - E (eq. 5.2.8) in
  // percent (eq. 5.4.13 with the limit 1), protected volume growing from now
  // (eq. 5.2.9-5.2.11; planner::protected_volume_axes).
  const int n = static_cast<int>(std::floor(planner_params.horizon_s / assess_dt_s + 1e-9));
  double worst = 0.0;
  double smallest_e = 1e300;
  double route_sum = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double tau = k * assess_dt_s;
    const TrajectoryPoint p = plan.reference.at(now_s + tau);
    const Vec3 d = intruder.position_at(tau) - p.position_m;
    const planner::VolumeAxes axes = planner::protected_volume_axes(planner_params, tau);
    const double ai = axes.horizontal_m, bi = axes.vertical_m;
    const double e_h = (d.x() * d.x() + d.y() * d.y()) / (ai * ai);
    const double e_v = d.z() * d.z() / (bi * bi);
    const double e = e_h + e_v;
    worst = std::max(worst, (1.0 - e) * 100.0);
    if (route != nullptr) route_sum += (p.position_m - route->at(now_s + tau)).norm();
    // The sense where the plan comes closest, while it still converges.
    const Vec3 v_rel = intruder.velocity_at(tau) - p.velocity_mps;
    if (e < smallest_e && d.dot(v_rel) < 0.0) {
      smallest_e = e;
      if (e_v >= e_h) {
        a.sense = d.z() > 0.0 ? 1 : -1;  // intruder below (d down > 0): the host passes above
      } else {
        const double turn = d.x() * v_rel.y() - d.y() * v_rel.x();  // z of d x v_rel (NED: clockwise seen from above)
        a.sense = turn >= 0.0 ? 2 : -2;
      }
    }
  }
  a.trajectory_collision_pct = worst;
  if (route != nullptr) a.route_deviation_m = route_sum / (n + 1);
  // Flyability risk: the max performance violation of the solve (the part
  // already flown included: conservative, and the same number for every shift).
  a.flyability_pct = plan.flyability_pct;
  // Deviation risk.
  a.deviation_m = (host_position_m - start.position_m).norm();
  a.metric = selection_metric(a, weights);
  return a;
}

double selection_metric(const PlanAssessment& a, const AssessorWeights& w) {
  auto beyond_dead_zone = [&](double pct) { return pct > w.violation_dead_zone_pct ? pct : 0.0; };
  return w.direct_collision * (a.direct_collision ? 1.0 : 0.0) +
         w.trajectory_collision * beyond_dead_zone(a.trajectory_collision_pct) / w.trajectory_collision_scale_pct +
         w.flyability * beyond_dead_zone(a.flyability_pct) / w.flyability_scale_pct +
         w.deviation * a.deviation_m / w.deviation_scale_m;
}

PlanChoice select_plan(const PlanAssessment& previous, const PlanAssessment& fresh) {
  return fresh.metric <= previous.metric ? PlanChoice::fresh : PlanChoice::previous;
}


std::size_t select_improved_plan(const std::vector<PlanAssessment>& candidates, const AssessorWeights& weights,
                                 double tracking_tolerance_m, bool keep_sense, int current_sense, bool* any_safe) {
  if (any_safe != nullptr) *any_safe = true;
  auto safe = [&](const PlanAssessment& a) {
    return !a.direct_collision && a.trajectory_collision_pct <= weights.violation_dead_zone_pct &&
           a.flyability_pct <= weights.violation_dead_zone_pct && a.deviation_m <= tracking_tolerance_m;
  };
  auto same_sense = [&](const PlanAssessment& a) { return a.sense == 0 || current_sense == 0 || a.sense == current_sense; };
  for (int pass = keep_sense ? 0 : 1; pass < 2; ++pass) {
    std::size_t best = candidates.size();
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const PlanAssessment& c = candidates[i];
      if (!safe(c) || (pass == 0 && !same_sense(c))) continue;
      if (best == candidates.size() || c.route_deviation_m < candidates[best].route_deviation_m) best = i;
    }
    if (best != candidates.size()) return best;
  }
  if (any_safe != nullptr) *any_safe = false;
  std::size_t best = 0;
  for (std::size_t i = 1; i < candidates.size(); ++i)
    if (candidates[i].metric < candidates[best].metric) best = i;
  return best;
}

}  // namespace cafarm
