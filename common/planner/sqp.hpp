#pragma once
// A small dense SQP method for the planner's NLP (n = 15 variables in a box,
// hundreds of smooth inequality rows), in the classical form of SLSQP (Kraft
// 1988) and Powell (1978):
//   - QP subproblem min 1/2 d'Bd + grad f'd  s.t.  c + J d <= 0,  box,
//     solved by the dual active-set method of dense_qp.hpp; if the linearised
//     rows are inconsistent, the elastic QP with one extra variable t >= 0
//     (c + J d <= t, cost + M t + 1/2 t^2) gives the least-violating step;
//   - damped BFGS update of B (Powell 1978) with the QP multipliers;
//   - line search on the L1 merit function f + sum rho_k max(0, c_k) with
//     SLSQP's penalty update rho_k = max(lambda_k, (rho_k + lambda_k) / 2).
// Deterministic: every limit is an evaluation or iteration count.
#include <Eigen/Core>
#include <functional>
#include <string>

#include "planner/dense_qp.hpp"

namespace cafarm::planner {

struct SqpFunctions {
  int constraints = 0;  // m, the rows of c
  // Cost and constraint rows (c <= 0 satisfied) at x; c is resized to m.
  std::function<void(const Eigen::VectorXd& x, double& f, Eigen::VectorXd& c)> value;
  // The same with the cost gradient and the constraint Jacobian J, written
  // negated into neg_jac (m x n, sized by the SQP): -J d >= c is the QP's
  // row block as it takes it (dense_qp.hpp), so the Jacobian is written once.
  std::function<void(const Eigen::VectorXd& x, double& f, Eigen::VectorXd& grad, Eigen::VectorXd& c,
                     Eigen::Ref<RowMatrix> neg_jac)>
      value_and_gradient;
};

struct SqpOptions {
  int max_evaluations = 120;        // value and value_and_gradient calls together
  double feasibility_tolerance = 1e-4;  // max_k c_k <= tol counts as feasible
  double step_tolerance = 1e-7;     // stop when ||x_new - x||_inf <= tol and feasible
  double cost_tolerance_rel = 1e-6; // stop when |f_new - f| <= tol (1 + |f|) and feasible
  // Stall stop: once a point is within stall_feasibility_tolerance, stop when the
  // best such cost has not improved by stall_improvement_rel (relative) for
  // stall_evaluations evaluations. The best point returned is chosen with the
  // same tolerance.
  double stall_feasibility_tolerance = 1e-4;
  int stall_evaluations = 5;
  // Infeasible stall: while no point is within stall_feasibility_tolerance, stop
  // when the least violation has not improved by infeasible_stall_improvement_rel
  // (relative) for infeasible_stall_evaluations evaluations (a critical case:
  // the elastic steps only trade cost against a violation that cannot go).
  int infeasible_stall_evaluations = 20;
  double infeasible_stall_improvement_rel = 1e-2;
  double stall_improvement_rel = 1e-3;
  double elastic_weight = 1e3;      // M of the elastic QP
  // Backtracking on the merit function: Armijo constant, trials per step, and
  // the clamp of the quadratic-interpolation step ratio (SLSQP's choices).
  double armijo = 1e-4;
  int line_search_trials = 10;
  double step_ratio_min = 0.1, step_ratio_max = 0.5;
  // Scale B = I by y'y / s'y before the first BFGS update (Shanno and Phua
  // 1978). Measured on the planner: warm re-plans (started near their answer)
  // gain, cold starts lose (docs/planner.md), so the planner sets it for a
  // start from a given initial guess only.
  bool scale_initial_hessian = false;
  // QP rows with c_k below -lazy_slack at the current point are searched lazily
  // (QpOptions::lazy_slack); the step is the same. On the planner (rows are
  // fractions of their limits) 0.1 cut the cold maximum time by half
  // (docs/planner.md).
  double lazy_slack = 0.1;
};

struct SqpResult {
  Eigen::VectorXd x;          // the best point: lowest cost among iterates within stall_feasibility_tolerance, else least violation
  double cost = 0.0;
  double max_violation = 0.0; // max(0, max_k c_k) at x
  int evaluations = 0;        // all calls
  int gradient_evaluations = 0;
  int iterations = 0;         // QP subproblems solved
  std::string status;         // why it stopped (informational)
};

// lower <= x <= upper is kept in every iterate (the QP has the box).
SqpResult solve_sqp(const SqpFunctions& fn, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                    const Eigen::VectorXd& upper, const SqpOptions& options = {});

}  // namespace cafarm::planner
