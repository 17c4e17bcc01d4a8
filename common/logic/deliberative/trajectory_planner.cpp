#include "logic/deliberative/trajectory_planner.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace cafarm {

namespace {

Vec3 within_planner_limits(const Vec3& v, const planner::PlannerParams& p) {
  const double vv = std::clamp(-v.z(), -p.vertical_speed_max_mps, p.vertical_speed_max_mps);
  const double speed = std::clamp(std::hypot(std::hypot(v.x(), v.y()), vv), p.speed_min_mps, p.speed_max_mps);
  const double vh = std::sqrt(std::max(0.0, speed * speed - vv * vv));
  const double vh_now = std::hypot(v.x(), v.y());
  const double track = std::atan2(v.y(), v.x());
  if (vh_now < 1e-9) return Vec3(vh, 0.0, -vv);
  return Vec3(vh * std::cos(track), vh * std::sin(track), -vv);
}

}  // namespace

planner::PlanningInputs planning_inputs(const ProjectedState& projected, const RouteState& route,
                                        const planner::PlannerParams& params, bool condition) {
  planner::PlanningInputs in;
  in.host.position_m = projected.host.position_m;
  in.host.velocity_mps = condition ? within_planner_limits(projected.host.velocity_mps, params)
                                   : projected.host.velocity_mps;
  in.host.acceleration_mps2 = projected.host.acceleration_mps2;  // eq. 5.3.14b
  in.host.airspeed_mps = in.host.velocity_mps.norm();
  in.intruder.position_m = projected.intruder.position_m;
  in.intruder.velocity_mps = projected.intruder.velocity_mps;
  in.route.point_m = route.at(projected.time_s);
  in.route.velocity_mps = route.velocity_mps;
  return in;
}

ResolutionPlan plan_resolution(const planner::Solver& solver, const DeliberativeParams& params,
                               const planner::PlannerParams& planner_params, const ProjectedState& projected,
                               const RouteState& route, const ResolutionPlan* warm) {
  auto answer = std::make_shared<PlannerAnswer>(PlannerAnswer{
      planner::PlanningProblem(planning_inputs(projected, route, planner_params, params.condition_projected_state),
                               planner_params),
      planner::PlanResult{}, projected.time_s});
  // Warm start (§6.2.2 "shifting the previous Resolution Plan"): the previous
  // planner answer shifted to the new origin.
  std::optional<Eigen::VectorXd> guess;
  if (warm != nullptr && warm->answer != nullptr) {
    const double dt = projected.time_s - warm->answer->planned_at_s;
    if (dt > 0.0 && dt < planner_params.horizon_s) {
      guess = planner::shift_plan(warm->answer->result, warm->answer->problem, answer->problem, dt);
    }
  }
  planner::SolverBudget budget;
  budget.max_evaluations = params.planner_max_evaluations;
  answer->result = solver.solve(answer->problem, budget, guess);

  // The resolution trajectory at the tracker's resolution, in absolute time.
  const std::vector<planner::KinematicSample> samples =
      answer->problem.sample_kinematics(answer->result.zbar, params.trajectory_sample_s);
  std::vector<TrajectoryPoint> points;
  points.reserve(samples.size());
  for (const planner::KinematicSample& s : samples) {
    points.push_back(TrajectoryPoint{projected.time_s + s.t_s, s.position_m, s.velocity_mps, s.acceleration_mps2});
  }
  ResolutionPlan plan;
  plan.reference = PlannedTrajectory(std::move(points));
  plan.execution_start_s = projected.time_s;
  plan.source = PlanSource::planner;
  plan.flyability_pct = answer->result.constraints.max_performance_violation_pct;
  plan.answer = std::move(answer);
  return plan;
}

}  // namespace cafarm
