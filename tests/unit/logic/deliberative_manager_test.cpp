// Unit tests of the deliberative logic's Trajectory Manager (thesis §6.2.2,
// Figure 6.5) on hand-made plans: the Plan Generator's shift and projected
// state, the four criteria of the Plan Assessor and the Plan Selector.
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "logic/deliberative/trajectory_manager.hpp"
#include "logic/deliberative/trajectory_planner.hpp"

namespace cafarm {
namespace {

const Vec3 kOrigin(0, 0, -3000);

TEST(DeliberativeManager, ShiftMovesTheExecutionStartAndTheProjectedState) {
  const ResolutionPlan plan = straight_line_plan(10.0, kOrigin, Vec3(100, 0, 0), 30.0, 0.1);
  EXPECT_EQ(plan.source, PlanSource::straight_line);
  EXPECT_DOUBLE_EQ(plan.execution_start_s, 10.0);
  const ResolutionPlan shifted = shift_plan_to(plan, 10.5);
  EXPECT_DOUBLE_EQ(shifted.execution_start_s, 10.5);
  EXPECT_DOUBLE_EQ(shifted.reference.start_s(), 10.0);  // the reference keeps its time origin
  const EstimatedIntruder intruder{Vec3(5000, 0, -3000), Vec3(-100, 0, 0)};
  const ProjectedState proj = projected_state(shifted, 0.5, intruder);
  EXPECT_DOUBLE_EQ(proj.time_s, 11.0);
  EXPECT_NEAR((proj.host.position_m - (kOrigin + Vec3(100, 0, 0))).norm(), 0.0, 1e-9);  // 1 s after 10 s
  EXPECT_NEAR((proj.intruder.position_m - Vec3(4950, 0, -3000)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((proj.intruder.velocity_mps - intruder.velocity_mps).norm(), 0.0, 1e-12);
  // Beyond the reference's end the plan continues straight at its final velocity.
  const ResolutionPlan late = shift_plan_to(plan, 39.8);
  EXPECT_NEAR((projected_state(late, 0.5, intruder).host.position_m - (kOrigin + Vec3(3030, 0, 0))).norm(), 0.0,
              1e-9);
}

TEST(DeliberativeManager, StraightLineProjectsWithTheMeasuredAcceleration) {
  const Vec3 a(0.4, 0.0, 0.2);
  const ResolutionPlan plan = straight_line_plan(10.0, kOrigin, Vec3(100, 0, 0), 30.0, 0.1, a);
  const ProjectedState proj = projected_state(plan, 0.5, EstimatedIntruder{});
  EXPECT_NEAR((proj.host.position_m - (kOrigin + Vec3(50.05, 0, 0.025))).norm(), 0.0, 1e-9);
  EXPECT_NEAR((proj.host.velocity_mps - Vec3(100.2, 0, 0.1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((proj.host.acceleration_mps2 - a).norm(), 0.0, 1e-12);
}

TEST(DeliberativePlanner, ProjectedVelocityIsBroughtInsideThePlannerLimits) {
  const planner::PlannerParams pp;  // 77..119 m/s, +-1968 ft/min
  ProjectedState proj;
  proj.time_s = 12.0;
  proj.host.position_m = kOrigin;
  proj.host.velocity_mps = Vec3(0, 122.5, 12.0);  // too fast, descending too fast
  const RouteState route{kOrigin, Vec3(0, 100, 0), 10.0};
  const planner::PlanningInputs raw = planning_inputs(proj, route, pp, false);
  EXPECT_NEAR((raw.host.velocity_mps - proj.host.velocity_mps).norm(), 0.0, 1e-12);
  EXPECT_NEAR((raw.route.point_m - (kOrigin + Vec3(0, 200, 0))).norm(), 0.0, 1e-9);  // route at 12 s
  const planner::PlanningInputs in = planning_inputs(proj, route, pp, true);
  EXPECT_NEAR(in.host.velocity_mps.norm(), pp.speed_max_mps, 1e-9);
  EXPECT_NEAR(in.host.velocity_mps.z(), pp.vertical_speed_max_mps, 1e-9);
  EXPECT_NEAR(std::atan2(in.host.velocity_mps.y(), in.host.velocity_mps.x()), std::atan2(1.0, 0.0), 1e-12);
  EXPECT_DOUBLE_EQ(in.host.airspeed_mps, in.host.velocity_mps.norm());
}

TEST(DeliberativeManager, AssessorCriteria) {
  const ConflictDetectionParams detection;  // 30 s, 500 ft
  const planner::PlannerParams pp;
  const AssessorWeights w;
  const EstimatedIntruder head_on{Vec3(2000, 0, -3000), Vec3(-100, 0, 0)};  // CPA in 10 s at the host's position
  // Straight at the intruder: direct collision, and the path goes through its centre (E = 0 -> 100 %).
  const ResolutionPlan at_it = straight_line_plan(0.0, kOrigin, Vec3(100, 0, 0), 30.0, 0.1);
  const PlanAssessment a = assess_plan(at_it, 0.0, kOrigin, head_on, detection, pp, w);
  EXPECT_TRUE(a.direct_collision);
  EXPECT_NEAR(a.trajectory_collision_pct, 100.0, 1e-9);
  EXPECT_DOUBLE_EQ(a.flyability_pct, 0.0);
  EXPECT_NEAR(a.deviation_m, 0.0, 1e-12);
  EXPECT_NEAR(a.metric, 1.0 + 1.0, 1e-9);
  // Flying away east: no alert, never inside the protected volume; the host
  // 30 m off the plan's start.
  const ResolutionPlan away = straight_line_plan(0.0, kOrigin, Vec3(0, 100, 0), 30.0, 0.1);
  const PlanAssessment b = assess_plan(away, 0.0, kOrigin + Vec3(0, 30, 0), EstimatedIntruder{Vec3(-2000, 0, -3000), Vec3(-100, 0, 0)},
                                       detection, pp, w);
  EXPECT_FALSE(b.direct_collision);
  EXPECT_DOUBLE_EQ(b.trajectory_collision_pct, 0.0);
  EXPECT_NEAR(b.deviation_m, 30.0, 1e-9);
  EXPECT_NEAR(b.metric, 30.0 / (500.0 * units::ft), 1e-12);
}

TEST(DeliberativeManager, SelectionMetricAndChoice) {
  AssessorWeights w;
  PlanAssessment feasible;  // everything zero
  feasible.flyability_pct = 0.5;  // inside the dead zone: counts zero
  feasible.metric = selection_metric(feasible, w);
  EXPECT_DOUBLE_EQ(feasible.metric, 0.0);
  PlanAssessment bad;
  bad.flyability_pct = 50.0;
  bad.trajectory_collision_pct = 20.0;
  bad.deviation_m = 500.0 * units::ft;
  bad.metric = selection_metric(bad, w);
  EXPECT_NEAR(bad.metric, 0.5 + 0.2 + 1.0, 1e-12);
  bad.direct_collision = true;
  bad.metric = selection_metric(bad, w);
  EXPECT_NEAR(bad.metric, 2.7, 1e-12);
  w.deviation = 0.0;
  EXPECT_NEAR(selection_metric(bad, w), 1.7, 1e-12);

  EXPECT_EQ(select_plan(bad, feasible), PlanChoice::fresh);
  EXPECT_EQ(select_plan(feasible, bad), PlanChoice::previous);
  EXPECT_EQ(select_plan(feasible, feasible), PlanChoice::fresh);  // ties: the new resolution trajectory
}

TEST(DeliberativeManager, SelectorPrefersTheCandidateThatMissesTheIntruder) {
  // Previous plan: straight at a head-on intruder; fresh plan: already offset
  // 600 m to the right and flying parallel. Both start at the host.
  const EstimatedIntruder intruder{Vec3(3000, 0, -3000), Vec3(-100, 0, 0)};
  const ResolutionPlan previous = straight_line_plan(0.0, kOrigin, Vec3(100, 0, 0), 30.0, 0.1);
  std::vector<TrajectoryPoint> pts;
  for (int k = 0; k <= 300; ++k) {
    const double t = 0.1 * k;
    // y(t) = 600 (1 - exp(-t / 2)) approximately: a smooth side-step.
    const double y = 600.0 * (1.0 - std::exp(-t / 2.0)), vy = 300.0 * std::exp(-t / 2.0);
    pts.push_back(TrajectoryPoint{t, kOrigin + Vec3(100 * t, y, 0), Vec3(100, vy, 0), Vec3(0, -vy / 2.0, 0)});
  }
  ResolutionPlan fresh;
  fresh.reference = PlannedTrajectory(std::move(pts));
  fresh.source = PlanSource::planner;
  fresh.flyability_pct = 5.0;
  const ConflictDetectionParams detection;
  const planner::PlannerParams pp;
  const AssessorWeights w;
  const PlanAssessment a_prev = assess_plan(previous, 0.0, kOrigin, intruder, detection, pp, w);
  const PlanAssessment a_fresh = assess_plan(fresh, 0.0, kOrigin, intruder, detection, pp, w);
  EXPECT_GT(a_prev.trajectory_collision_pct, 90.0);
  EXPECT_LT(a_fresh.trajectory_collision_pct, a_prev.trajectory_collision_pct);
  EXPECT_EQ(select_plan(a_prev, a_fresh), PlanChoice::fresh);
}

}  // namespace
}  // namespace cafarm
