#include "planner/sqp.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cafarm::planner {

namespace {

// Powell's (1978) damping: keep s'y >= kPowellDamping s'Bs so B stays positive definite.
constexpr double kPowellDamping = 0.2;

// An iterate. Its QP rows are [-J; I; -I]: the negated constraint Jacobian,
// then the box (lower - x <= d, d <= upper - x), so the QP of this point takes
// them as they are and the Jacobian is written once, by the evaluation.
struct Point {
  Eigen::VectorXd x, grad, c;
  RowMatrix qp_rows;
  double f = 0.0;

  // The Jacobian block is written by every evaluation with derivatives
  // before the rows are used, so only the box is initialised.
  void allocate(int n, int m) {
    qp_rows.resize(m + 2 * n, n);
    qp_rows.bottomRows(2 * n).setZero();
    for (int i = 0; i < n; ++i) {
      qp_rows(m + i, i) = 1.0;
      qp_rows(m + n + i, i) = -1.0;
    }
  }
  auto neg_jac() { return qp_rows.topRows(c.size()); }
  auto neg_jac() const { return qp_rows.topRows(c.size()); }
};

double max_violation(const Eigen::VectorXd& c) { return c.size() == 0 ? 0.0 : std::max(0.0, c.maxCoeff()); }

double merit(double f, const Eigen::VectorXd& c, const Eigen::VectorXd& rho) {
  return f + rho.dot(c.cwiseMax(0.0));
}

// The QP subproblem in the ">=" form of dense_qp.hpp. Rows: -J d >= c (the
// linearised c + J d <= 0), then the box lower - x <= d <= upper - x: the
// point's own rows. With elastic, a last variable t >= 0 relaxes every
// linearised row (c + J d <= t), in rows built here.
QpResult solve_subproblem(const Point& p, const Eigen::MatrixXd& B, const Eigen::VectorXd& lower,
                          const Eigen::VectorXd& upper, bool elastic, const SqpOptions& opt, RowMatrix& elastic_rows,
                          Eigen::VectorXd& rhs) {
  const int n = static_cast<int>(p.x.size());
  const int m = static_cast<int>(p.c.size());
  const int nv = elastic ? n + 1 : n;
  const int nr = m + 2 * n + (elastic ? 1 : 0);
  rhs.resize(nr);
  rhs.head(m) = p.c;
  for (int i = 0; i < n; ++i) {
    rhs[m + i] = lower[i] - p.x[i];
    rhs[m + n + i] = p.x[i] - upper[i];
  }
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nv, nv);
  G.topLeftCorner(n, n) = B;
  Eigen::VectorXd a = Eigen::VectorXd::Zero(nv);
  a.head(n) = p.grad;
  QpOptions qo;
  qo.lazy_slack = opt.lazy_slack;
  if (!elastic) return solve_dense_qp(G, a, p.qp_rows, rhs, qo);
  elastic_rows.resize(nr, nv);
  elastic_rows.leftCols(n).topRows(nr - 1) = p.qp_rows;
  elastic_rows.col(n).head(m).setOnes();
  elastic_rows.col(n).tail(nr - m).setZero();
  elastic_rows.row(nr - 1).setZero();
  elastic_rows(nr - 1, n) = 1.0;  // t >= 0
  rhs[nr - 1] = 0.0;
  G(n, n) = 1.0;
  a[n] = opt.elastic_weight;
  return solve_dense_qp(G, a, elastic_rows, rhs, qo);
}

}  // namespace

SqpResult solve_sqp(const SqpFunctions& fn, const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                    const Eigen::VectorXd& upper, const SqpOptions& opt) {
  const int n = static_cast<int>(x0.size());
  SqpResult out;
  const int m = fn.constraints;
  // The rows must be the m the QP's rows were sized for.
  auto check_rows = [m](const Eigen::VectorXd& c, const char* function) {
    if (c.size() != m)
      throw std::invalid_argument(std::string("solve_sqp: ") + function + "() gave " + std::to_string(c.size()) +
                                  " constraint rows, SqpFunctions::constraints says " + std::to_string(m));
  };
  auto full = [&](Point& p) {
    p.c.resize(m);
    fn.value_and_gradient(p.x, p.f, p.grad, p.c, p.neg_jac());
    check_rows(p.c, "value_and_gradient");
    ++out.evaluations;
    ++out.gradient_evaluations;
  };

  Point cur, next;
  cur.allocate(n, m);
  next.allocate(n, m);
  cur.x = x0.cwiseMax(lower).cwiseMin(upper);
  full(cur);

  // Best point so far: the lowest-cost feasible one, else the least violating.
  bool has_feasible = false;
  double best_cost = 0.0, best_violation = max_violation(cur.c);
  out.x = cur.x;
  out.cost = cur.f;
  out.max_violation = best_violation;
  int stall = 0, infeasible_stall = 0;
  auto consider = [&](const Eigen::VectorXd& x, double f, const Eigen::VectorXd& c) {
    const double v = max_violation(c);
    if (!has_feasible) {
      if (v < best_violation * (1.0 - opt.infeasible_stall_improvement_rel))
        infeasible_stall = 0;
      else
        ++infeasible_stall;
    }
    if (v <= opt.stall_feasibility_tolerance) {
      if (!has_feasible || f < best_cost - opt.stall_improvement_rel * std::max(1.0, std::fabs(best_cost)))
        stall = 0;
      else
        ++stall;
      if (!has_feasible || f < best_cost) {
        has_feasible = true;
        best_cost = f;
        out.x = x;
        out.cost = f;
        out.max_violation = v;
      }
    } else if (!has_feasible && v < best_violation) {
      best_violation = v;
      out.x = x;
      out.cost = f;
      out.max_violation = v;
    }
  };
  consider(cur.x, cur.f, cur.c);

  Eigen::MatrixXd B = Eigen::MatrixXd::Identity(n, n);
  bool b_is_identity = true;
  Eigen::VectorXd rho = Eigen::VectorXd::Zero(m);
  bool elastic = false;
  RowMatrix elastic_rows;
  Eigen::VectorXd qp_rhs;
  out.status = "evaluation budget spent";

  while (out.evaluations < opt.max_evaluations) {
    QpResult qp;
    if (!elastic) {
      qp = solve_subproblem(cur, B, lower, upper, false, opt, elastic_rows, qp_rhs);
      if (qp.infeasible) elastic = true;
    }
    if (elastic) qp = solve_subproblem(cur, B, lower, upper, true, opt, elastic_rows, qp_rhs);
    ++out.iterations;
    if (!qp.solved) {
      if (b_is_identity) {
        out.status = "QP subproblem failed";
        break;
      }
      B.setIdentity();  // as SLSQP: restart the quasi-Newton matrix
      b_is_identity = true;
      continue;
    }
    const Eigen::VectorXd d = qp.x.head(n);
    const Eigen::VectorXd lambda = qp.multipliers.head(m);
    if (elastic && qp.x[n] <= opt.feasibility_tolerance) elastic = false;  // consistent again

    for (int k = 0; k < m; ++k) rho[k] = std::max(lambda[k], 0.5 * (rho[k] + lambda[k]));
    const double phi0 = merit(cur.f, cur.c, rho);
    // c + J d, as c - (-J) d: negation is exact, so the same bits.
    const Eigen::VectorXd linear = cur.c - cur.neg_jac() * d;
    const double slope = cur.grad.dot(d) + rho.dot(linear.cwiseMax(0.0) - cur.c.cwiseMax(0.0));
    if (d.cwiseAbs().maxCoeff() <= opt.step_tolerance) {  // a KKT point of the (elastic) subproblem
      out.status = max_violation(cur.c) <= opt.feasibility_tolerance ? "converged (zero step)"
                                                                     : "stationary while infeasible";
      break;
    }

    // Backtracking on the merit function; the first trial carries gradients.
    double alpha = 1.0;
    bool accepted = false, have_gradient = false;
    for (int trial = 0; trial < opt.line_search_trials && out.evaluations < opt.max_evaluations; ++trial) {
      next.x = (cur.x + alpha * d).cwiseMax(lower).cwiseMin(upper);
      if (trial == 0) {
        full(next);
        have_gradient = true;
      } else {
        fn.value(next.x, next.f, next.c);
        check_rows(next.c, "value");
        ++out.evaluations;
        have_gradient = false;
      }
      consider(next.x, next.f, next.c);
      const double phi = merit(next.f, next.c, rho);
      const bool ok = slope < 0.0 ? phi <= phi0 + opt.armijo * alpha * slope : phi <= phi0;
      if (ok) {
        accepted = true;
        break;
      }
      double a2 = opt.step_ratio_min * alpha;
      if (slope < 0.0) {
        const double denom = 2.0 * (phi - phi0 - alpha * slope);
        if (denom > 0.0) a2 = -slope * alpha * alpha / denom;
      }
      alpha = std::clamp(a2, opt.step_ratio_min * alpha, opt.step_ratio_max * alpha);
    }
    if (!accepted) {
      if (b_is_identity) {
        out.status = "line search failed";
        break;
      }
      B.setIdentity();
      b_is_identity = true;
      continue;
    }
    if (!have_gradient) {
      if (out.evaluations >= opt.max_evaluations) break;
      full(next);
    }

    // Damped BFGS on the Lagrangian gradient (Powell 1978).
    const Eigen::VectorXd s = next.x - cur.x;
    Eigen::VectorXd y = next.grad - cur.grad;
    for (int k = 0; k < m; ++k)
      if (lambda[k] > 0.0) y -= lambda[k] * (next.qp_rows.row(k) - cur.qp_rows.row(k)).transpose();  // += lambda (J' - J)
    if (b_is_identity && opt.scale_initial_hessian) {  // Shanno-Phua: B = (y'y / s'y) I
      const double sy0 = s.dot(y);
      if (sy0 > 1e-16) B *= y.squaredNorm() / sy0;
    }
    const Eigen::VectorXd Bs = B * s;
    const double sBs = s.dot(Bs);
    double sy = s.dot(y);
    if (sBs > 1e-16) {
      if (sy < kPowellDamping * sBs) {
        const double theta = (1.0 - kPowellDamping) * sBs / (sBs - sy);
        y = theta * y + (1.0 - theta) * Bs;
        sy = s.dot(y);
      }
      if (sy > 1e-16) {
        B += y * y.transpose() / sy - Bs * Bs.transpose() / sBs;
        b_is_identity = false;
      }
    }

    const double step = s.cwiseAbs().maxCoeff();
    const double df = std::fabs(next.f - cur.f);
    std::swap(cur, next);
    const bool feasible = max_violation(cur.c) <= opt.feasibility_tolerance;
    if (feasible && (step <= opt.step_tolerance || df <= opt.cost_tolerance_rel * (1.0 + std::fabs(cur.f)))) {
      out.status = "converged";
      break;
    }
    if (has_feasible && stall >= opt.stall_evaluations) {
      out.status = "stalled (feasible, cost not improving)";
      break;
    }
    if (!has_feasible && infeasible_stall >= opt.infeasible_stall_evaluations) {
      out.status = "stalled (infeasible, violation not improving)";
      break;
    }
  }
  return out;
}

}  // namespace cafarm::planner
