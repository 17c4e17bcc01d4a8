#pragma once
// Trajectory Manager of the deliberative logic (thesis §6.2.2, Figures 6.4,
// 6.5): keeps the resolution plan and updates it every planning update with
// the Plan Generator, the Plan Assessor and the Plan Selector.
//
// A resolution plan (Figure 6.5) is
//   reference trajectory  the whole trajectory it came from (a planner
//                         answer, or the straight-line projection of the
//                         navigation state when no plan exists yet);
//   execution trajectory  the reference from the current update on (what the
//                         Trajectory Tracker flies); here the reference plus
//                         the time execution_start_s it is executed from;
//   projected state       the execution trajectory one planning period ahead
//                         with the intruder projected linearly: the
//                         Trajectory Planner's input (§6.2.1).
// At update i the Plan Generator shifts the previous plan and the resolution
// trajectory planned at i-1 (which starts at i: it was planned from the state
// projected to i) to the current time; the Assessor scores both on the four
// criteria of §6.2.2 and the Selector keeps the smaller weighted normalised sum.
//
// All positions and velocities @frame N, times absolute simulation time [s].
#include <memory>
#include <vector>

#include "core/frames.hpp"
#include "core/signals.hpp"
#include "logic/cpa.hpp"
#include "logic/deliberative/deliberative_params.hpp"
#include "logic/deliberative/trajectory_tracker.hpp"
#include "planner/problem.hpp"
#include "planner/solver.hpp"  // PlanResult

namespace cafarm {

enum class PlanSource : std::uint8_t {
  straight_line = 0,  // the navigation state projected (Figure 6.5, no plan yet)
  planner = 1,        // a Trajectory Planner answer
  reactive = 2,       // the baseline's geometric resolution (§3.6.2) as a straight line (improved logic only)
};

// What a planner answer carries besides its trajectory: the flyability of
// its solve and what a warm start of the next solve needs (shift_plan).
struct PlannerAnswer {
  planner::PlanningProblem problem;
  planner::PlanResult result;
  double planned_at_s = 0.0;  // absolute time of the problem's origin (the projected instant)
};

struct ResolutionPlan {
  PlannedTrajectory reference;
  double execution_start_s = 0.0;
  PlanSource source = PlanSource::straight_line;
  // Max performance violation of the planner's solve [%] (Remark 5.4); 0 for a straight line.
  double flyability_pct = 0.0;
  // Straight-line plans: the host's latest measured acceleration (set when
  // the line is made and before each planner request). The projected state is extrapolated with it over the planning
  // period and hands it to the planner as the initial acceleration (eq.
  // 5.3.14b): a zero acceleration the aircraft cannot fly (e.g. holding the
  // speed while descending at idle) makes every plan infeasible from its first point.
  Vec3 host_acceleration_mps2 = Vec3::Zero();
  // Present for planner plans (shared: plans are copied between updates).
  std::shared_ptr<const PlannerAnswer> answer;
};

// The intruder as the logic knows it at one instant (the conflict picture's estimate).
struct EstimatedIntruder {
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_mps = Vec3::Zero();
  // The improved logic's acceleration estimate (Improvements::accel), applied
  // for at most accel_time_max_s of a prediction; zero: the linear projection
  // of eq. 5.2.10 (the thesis's).
  Vec3 acceleration_mps2 = Vec3::Zero();
  double accel_time_max_s = 0.0;
  // Predicted position tau seconds ahead.
  Vec3 position_at(double tau_s) const {
    const double ta = tau_s < accel_time_max_s ? tau_s : accel_time_max_s;
    return position_m + tau_s * velocity_mps + (0.5 * ta * ta + ta * (tau_s - ta)) * acceleration_mps2;
  }
  Vec3 velocity_at(double tau_s) const {
    return velocity_mps + (tau_s < accel_time_max_s ? tau_s : accel_time_max_s) * acceleration_mps2;
  }
};

// The host's route (L1 of eq. 5.2.21): straight, at a constant velocity.
struct RouteState {
  Vec3 point_m = Vec3::Zero();       // route position at time_s @frame N
  Vec3 velocity_mps = Vec3::Zero();  // constant @frame N
  double time_s = 0.0;
  Vec3 at(double t_s) const { return point_m + (t_s - time_s) * velocity_mps; }
};

// The Trajectory Planner's input (Figure 6.2): host and intruder at time_s.
struct ProjectedState {
  double time_s = 0.0;
  TrajectoryPoint host;       // from the execution trajectory
  EstimatedIntruder intruder;     // linear projection
};

// Figure 6.5, update i-1 "otherwise": a straight line from the host's
// position at `velocity_mps`, reference = execution trajectory, from now.
ResolutionPlan straight_line_plan(double now_s, const Vec3& position_m, const Vec3& velocity_mps,
                                  double duration_s, double dt_s,
                                  const Vec3& host_acceleration_mps2 = Vec3::Zero());

// Plan Generator: the plan shifted so that its execution trajectory starts at now_s.
ResolutionPlan shift_plan_to(const ResolutionPlan& plan, double now_s);

// The projected state one planning period after the plan's execution start:
// the execution trajectory there (planner plans), or the constant-acceleration
// extrapolation of the navigation state (straight-line plans).
ProjectedState projected_state(const ResolutionPlan& plan, double period_s, const EstimatedIntruder& intruder_now);

// The four criteria of the Plan Assessor (§6.2.2).
struct PlanAssessment {
  bool direct_collision = false;     // eq. 3.6.10 holds at the plan's initial state
  double trajectory_collision_pct = 0.0;  // max obstacle violation (1 - E) over the plan [%] (eq. 5.2.8, 5.2.13)
  double flyability_pct = 0.0;       // max performance violation over the plan [%]
  double deviation_m = 0.0;          // |p_H - p(plan start)|
  double metric = 0.0;               // the Selector's weighted normalised sum
  // For the improved selector (select_improved_plan), not part of the thesis's metric:
  double route_deviation_m = 0.0;    // mean |p_plan - p_route| over the assessed horizon
  // Which way the plan passes the intruder where it comes closest to the
  // volume (smallest E): +1 above, -1 below (the vertical term of E dominates),
  // +2 / -2 with the line of sight turning clockwise / anticlockwise seen
  // from above (the horizontal term dominates); 0 when the plan never converges.
  int sense = 0;
};

// Scores `plan` at now_s against the intruder estimate: the obstacle
// constraint is evaluated every `assess_dt_s` over one planning horizon from
// now with the growing protected volume of eq. 5.2.9-5.2.11 (time from now).
// With `route`, also the route deviation (the improved selector's preference).
PlanAssessment assess_plan(const ResolutionPlan& plan, double now_s, const Vec3& host_position_m,
                           const EstimatedIntruder& intruder, const ConflictDetectionParams& detection,
                           const planner::PlannerParams& planner_params, const AssessorWeights& weights,
                           double assess_dt_s = 0.5, const RouteState* route = nullptr);

// The Selector's metric: sum of w_k criterion_k / scale_k, violations inside
// the dead zone counting zero.
double selection_metric(const PlanAssessment& a, const AssessorWeights& weights);

enum class PlanChoice : std::uint8_t { previous = 0, fresh = 1 };
// Smaller metric wins; ties go to the fresh resolution trajectory.
PlanChoice select_plan(const PlanAssessment& previous, const PlanAssessment& fresh);

// The improved logic's Plan Selector (CAS-<t>-<d>-TPX): a candidate is safe
// when it has no direct collision risk, its trajectory collision and
// flyability risks are inside the dead zone and the host is within
// tracking_tolerance_m of it. Among the safe candidates the smallest route
// deviation wins; with `keep_sense` (hysteresis) candidates that pass the
// intruder the other way than `current_sense` are considered only when no
// candidate of the current sense (or of none) is safe. Without a safe
// candidate the smallest thesis metric wins. Ties go to the earlier
// candidate. Returns the index into `candidates` (not empty).
// `any_safe` (optional) tells whether a safe candidate was found.
std::size_t select_improved_plan(const std::vector<PlanAssessment>& candidates, const AssessorWeights& weights,
                                 double tracking_tolerance_m, bool keep_sense, int current_sense,
                                 bool* any_safe = nullptr);

}  // namespace cafarm
