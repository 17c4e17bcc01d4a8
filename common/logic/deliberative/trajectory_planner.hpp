#pragma once
// Trajectory Planner of the deliberative logic (thesis §6.2.1, Figure 6.2):
// runs the trajectory planning algorithm of Chapter 5 (common/planner/) on the
// projected state handed over by the Trajectory Manager.
//
// In:  the projected state (host position, velocity, acceleration and
//      intruder estimate one planning period ahead, @frame N), the route, the
//      previous plan (warm start), the planner's parameters and budget.
// Out: the resolution trajectory as a ResolutionPlan whose reference starts at
//      the projected instant, with the solve's flyability (max performance
//      violation) and what the next warm start needs.
// Latency (§6.2.1): the caller uses the answer one planning period later, at
// the projected instant, whatever the real solve time; the budget is problem
// evaluations, never wall time, so the answer is deterministic.
#include "logic/deliberative/trajectory_manager.hpp"

namespace cafarm {

// The planner's inputs for a projected state: no wind, so the airspeed of the
// planning model is the inertial speed (as planner::advance_inputs does).
// With `condition`, the host velocity is brought inside the planner's limits:
// vertical speed clamped to +-vertical_speed_max_mps, then the speed to
// [speed_min_mps, speed_max_mps] keeping the direction (horizontal part rescaled).
planner::PlanningInputs planning_inputs(const ProjectedState& projected, const RouteState& route,
                                        const planner::PlannerParams& params, bool condition);

// Solves and wraps the answer. `warm`: the plan to warm-start from (used only
// when it is a planner plan planned at most one horizon earlier); nullptr for a cold start.
// `planner_params`: the planner parameters of this request (params.planner, or
// the improved logic's error-budget volume); the rest comes from `params`.
ResolutionPlan plan_resolution(const planner::Solver& solver, const DeliberativeParams& params,
                               const planner::PlannerParams& planner_params, const ProjectedState& projected,
                               const RouteState& route, const ResolutionPlan* warm);

}  // namespace cafarm
