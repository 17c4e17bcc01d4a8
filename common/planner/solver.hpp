#pragma once
// Solvers of the transcribed planning NLP (Problem 5.3.1) behind one interface,
// in the style of OMPL planners: solve(problem, budget, optional initial guess) ->
// result with class, constraint summary, counts and wall time.
//
// Feasibility and the Table 5.3 class are ALWAYS re-computed from the problem's own
// constraint vector at the returned point, never taken from a solver's status.
// All solvers are deterministic: their budgets are evaluations / iterations; the
// wall time is measured and reported only.
//
// Solvers (make_solver names):
//   "hooke-jeeves"  two-stage Hooke-Jeeves, Algorithms C.1/C.2, Table C.1 (§5.4.4):
//                   stage 1 min ||c+||^2 (eq. 5.4.20), stage 2 min F + rho ||kappa c+||^2 (eq. 5.4.21)
//   "sqp"           the project's own dense SQP (sqp.hpp, dense_qp.hpp) with forward-mode
//                   AD gradients, deterministic multi-start: the fastest (docs/planner.md)
//   "hj-sqp"        Hooke-Jeeves stage 1 as the seed of sqp
//   "slsqp"         NLopt LD_SLSQP with the same gradients and multi-start
//   "hj-slsqp"      Hooke-Jeeves stage 1 as the seed of SLSQP
//   "ipopt"         Ipopt 3.11 (TNLP, exact first derivatives, L-BFGS Hessian); a
//                   process-wide mutex keeps two Ipopt solves from running at once
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "planner/params.hpp"
#include "planner/problem.hpp"

namespace cafarm::planner {

struct SolverBudget {
  int max_evaluations = 0;  // problem evaluations (constraints [+ cost] at one point); 0 = solver default
  int max_iterations = 0;   // solver iterations (gradient solvers); 0 = solver default
};

struct PlanResult {
  std::string solver;
  VecZ zbar = VecZ::Zero();             // scaled reduced variables (solver space)
  Eigen::VectorXd xi;                   // the 15 variables in the order of eq. 5.3.19 (physical, SI)
  ResultClass result_class = ResultClass::both_infeasible;
  ConstraintSummary constraints;
  Eigen::VectorXd constraint_vector;    // the 17 N + 1 rows at zbar (eq. 5.3.23, percent), re-computed
  double cost = 0.0;                    // scaled cost F-bar (eq. 5.4.14)
  double min_volume_ratio = 0.0;        // min_t sqrt(E(t)) on a 0.1 s grid (> 1: outside)
  int evaluations = 0;                  // problem evaluations (incl. those with gradients)
  int gradient_evaluations = 0;         // evaluations that also produced derivatives
  // Table 5.2's "constraint satisfaction" stage: Hooke-Jeeves stage 1 (also as the
  // seed of hj-sqp / hj-slsqp); for a gradient solver alone, the evaluations up to
  // the first point within the feasible tolerance (all of them when none). The
  // rest (evaluations - stage1_evaluations) is the cost minimisation stage.
  int stage1_evaluations = 0;
  int iterations = 0;                   // solver iterations (Hooke-Jeeves: step sizes used)
  double wall_ms = 0.0;                 // measured, never used for stopping
  double cpu_ms = 0.0;                  // this thread's CPU time for the solve (less load-sensitive)
  std::string status;                   // solver-specific text, informational only
  bool feasible() const { return result_class == ResultClass::feasible; }
};

class Solver {
 public:
  virtual ~Solver() = default;
  virtual std::string name() const = 0;
  // initial_guess: the 15 variables of eq. 5.3.19 (e.g. from shift_plan); clamped
  // into the reduced solution space. Without it the solver starts from eq. 5.4.10.
  virtual PlanResult solve(const PlanningProblem& problem, const SolverBudget& budget,
                           const std::optional<Eigen::VectorXd>& initial_guess) const = 0;
};

// Names: see the list above. Throws std::invalid_argument on an unknown name.
std::unique_ptr<Solver> make_solver(const std::string& name, const HookeJeevesParams& hj = {});
std::vector<std::string> solver_names();

// CPU time of the calling thread [ms] (CLOCK_THREAD_CPUTIME_ID).
double thread_cpu_ms();

// Builds the result at zbar: constraint re-check, class, cost, xi, minimum volume ratio.
PlanResult finish_result(const PlanningProblem& problem, const VecZ& zbar, std::string solver_name);

// Warm start for re-planning dt later (§6.2: the planner re-plans at 2 Hz): the
// previous plan shifted by dt, expressed as eq. 5.3.19 variables of next_problem
// (its origin is next_problem's host position). The final state is extrapolated
// dt beyond the old horizon with the old final velocity; the initial jerk is the
// old plan's jerk at dt.
Eigen::VectorXd shift_plan(const PlanResult& previous, const PlanningProblem& previous_problem,
                           const PlanningProblem& next_problem, double dt_s);

// Inputs dt later if the host flies the plan exactly and the intruder flies straight:
// host state from the plan at dt, intruder moved linearly, route unchanged.
PlanningInputs advance_inputs(const PlanResult& plan, const PlanningProblem& problem, double dt_s);

}  // namespace cafarm::planner
