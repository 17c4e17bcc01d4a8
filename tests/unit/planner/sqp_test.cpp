// The planner's dense QP (Goldfarb-Idnani) and SQP against analytic solutions,
// and the QP's KKT conditions on random problems (property test).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "planner/dense_qp.hpp"
#include "planner/sqp.hpp"

namespace cafarm::planner {
namespace {

RowMatrix rows(std::initializer_list<std::initializer_list<double>> r) {
  RowMatrix m(static_cast<Eigen::Index>(r.size()), static_cast<Eigen::Index>(r.begin()->size()));
  int i = 0;
  for (const auto& row : r) {
    int j = 0;
    for (double v : row) m(i, j++) = v;
    ++i;
  }
  return m;
}

TEST(DenseQp, UnconstrainedMinimumWhenNoRowBinds) {
  Eigen::MatrixXd G(2, 2);
  G << 2.0, 0.5, 0.5, 1.0;
  const Eigen::Vector2d a(-1.0, 2.0);
  const RowMatrix C = rows({{1.0, 0.0}});
  const Eigen::VectorXd b = Eigen::VectorXd::Constant(1, -100.0);
  const QpResult r = solve_dense_qp(G, a, C, b);
  ASSERT_TRUE(r.solved);
  const Eigen::VectorXd expected = -G.ldlt().solve(a);
  EXPECT_NEAR((r.x - expected).norm(), 0.0, 1e-12);
  EXPECT_TRUE(r.active.empty());
  EXPECT_EQ(r.multipliers[0], 0.0);
}

TEST(DenseQp, OneActiveRowAnalytic) {
  // min 1/2 |x|^2 - x1 - x2  s.t.  x1 + x2 <= 1 (written -x1 - x2 >= -1):
  // x = (1/2, 1/2), multiplier 1/2.
  const Eigen::MatrixXd G = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::Vector2d a(-1.0, -1.0);
  const RowMatrix C = rows({{-1.0, -1.0}});
  const Eigen::VectorXd b = Eigen::VectorXd::Constant(1, -1.0);
  const QpResult r = solve_dense_qp(G, a, C, b);
  ASSERT_TRUE(r.solved);
  EXPECT_NEAR(r.x[0], 0.5, 1e-12);
  EXPECT_NEAR(r.x[1], 0.5, 1e-12);
  EXPECT_NEAR(r.multipliers[0], 0.5, 1e-12);
}

TEST(DenseQp, BoxClampsTheUnconstrainedMinimum) {
  // min 1/2 |x - c|^2 with 0 <= x <= 1: x = clamp(c).
  const Eigen::MatrixXd G = Eigen::MatrixXd::Identity(3, 3);
  const Eigen::Vector3d c(2.0, -0.5, 0.25);
  RowMatrix C = RowMatrix::Zero(6, 3);
  Eigen::VectorXd b(6);
  for (int i = 0; i < 3; ++i) {
    C(i, i) = 1.0;       // x_i >= 0
    b[i] = 0.0;
    C(3 + i, i) = -1.0;  // x_i <= 1
    b[3 + i] = -1.0;
  }
  const QpResult r = solve_dense_qp(G, -c, C, b);
  ASSERT_TRUE(r.solved);
  EXPECT_NEAR(r.x[0], 1.0, 1e-12);
  EXPECT_NEAR(r.x[1], 0.0, 1e-12);
  EXPECT_NEAR(r.x[2], 0.25, 1e-12);
  EXPECT_NEAR(r.multipliers[3], 1.0, 1e-12);  // upper bound of x0: gradient x0 - c0 = -1
  EXPECT_NEAR(r.multipliers[1], 0.5, 1e-12);  // lower bound of x1
}

TEST(DenseQp, DetectsInfeasibleRows) {
  // x >= 1 and x <= 0.
  const Eigen::MatrixXd G = Eigen::MatrixXd::Identity(1, 1);
  const Eigen::VectorXd a = Eigen::VectorXd::Zero(1);
  const RowMatrix C = rows({{1.0}, {-1.0}});
  Eigen::VectorXd b(2);
  b << 1.0, 0.0;
  const QpResult r = solve_dense_qp(G, a, C, b);
  EXPECT_FALSE(r.solved);
  EXPECT_TRUE(r.infeasible);
}

TEST(DenseQp, RefusesAnIndefiniteHessian) {
  Eigen::MatrixXd G(2, 2);
  G << 1.0, 0.0, 0.0, -1.0;
  const QpResult r = solve_dense_qp(G, Eigen::Vector2d::Zero(), rows({{1.0, 0.0}}), Eigen::VectorXd::Zero(1));
  EXPECT_FALSE(r.solved);
  EXPECT_FALSE(r.infeasible);
}

// Property: on random feasible QPs (n 16, m 300, with many parallel-ish rows as
// the planner's collocation rows are) the answer satisfies the KKT conditions,
// and the lazy-row search gives the same point.
TEST(DenseQp, RandomProblemsSatisfyKkt) {
  std::mt19937_64 gen(20261214);
  std::normal_distribution<double> N01(0.0, 1.0);
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  const int n = 16, m = 300;
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::MatrixXd A(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) A(i, j) = N01(gen);
    const Eigen::MatrixXd G = A * A.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd a(n), x0(n);
    for (int i = 0; i < n; ++i) {
      a[i] = 10.0 * N01(gen);
      x0[i] = N01(gen);
    }
    RowMatrix C(m, n);
    Eigen::VectorXd base(n);
    for (int i = 0; i < m; ++i) {
      if (i % 10 == 0)
        for (int j = 0; j < n; ++j) base[j] = N01(gen);
      for (int j = 0; j < n; ++j) C(i, j) = base[j] + 0.05 * N01(gen);  // ten near-parallel rows per family
    }
    Eigen::VectorXd b(m);
    for (int i = 0; i < m; ++i) b[i] = C.row(i).dot(x0) - 2.0 * U01(gen);  // x0 strictly feasible

    const QpResult r = solve_dense_qp(G, a, C, b);
    ASSERT_TRUE(r.solved) << "trial " << trial;
    const Eigen::VectorXd slack = C * r.x - b;
    EXPECT_GE(slack.minCoeff(), -1e-8) << "primal feasibility, trial " << trial;
    EXPECT_GE(r.multipliers.minCoeff(), 0.0) << "dual feasibility, trial " << trial;
    const Eigen::VectorXd stationarity = G * r.x + a - C.transpose() * r.multipliers;
    EXPECT_LT(stationarity.cwiseAbs().maxCoeff(), 1e-7 * (1.0 + a.cwiseAbs().maxCoeff())) << "trial " << trial;
    EXPECT_LT(std::fabs(r.multipliers.dot(slack)), 1e-7) << "complementarity, trial " << trial;

    QpOptions lazy;
    lazy.lazy_slack = 0.5;
    const QpResult l = solve_dense_qp(G, a, C, b, lazy);
    ASSERT_TRUE(l.solved);
    EXPECT_LT((l.x - r.x).cwiseAbs().maxCoeff(), 1e-8) << "lazy rows, trial " << trial;
  }
}

// A constrained NLP with a known solution: min (x-2)^2 + (y-1)^2 s.t. x^2 <= y
// (written x^2 - y <= 0) and x + y <= 2, box [-5, 5]^2. Solution (1, 1)
// (the parabola and the line cross there; the unconstrained minimum violates both).
SqpFunctions hs_like() {
  SqpFunctions fn;
  auto eval = [](const Eigen::VectorXd& x, double& f, Eigen::VectorXd& c) {
    f = (x[0] - 2.0) * (x[0] - 2.0) + (x[1] - 1.0) * (x[1] - 1.0);
    c.resize(2);
    c[0] = x[0] * x[0] - x[1];
    c[1] = x[0] + x[1] - 2.0;
  };
  fn.constraints = 2;
  fn.value = eval;
  fn.value_and_gradient = [eval](const Eigen::VectorXd& x, double& f, Eigen::VectorXd& g, Eigen::VectorXd& c,
                                 Eigen::Ref<RowMatrix> neg_jac) {
    eval(x, f, c);
    g.resize(2);
    g << 2.0 * (x[0] - 2.0), 2.0 * (x[1] - 1.0);
    neg_jac << -2.0 * x[0], 1.0, -1.0, -1.0;  // -J
  };
  return fn;
}

TEST(Sqp, SolvesASmallConstrainedProblem) {
  SqpOptions opt;
  opt.max_evaluations = 200;
  opt.stall_evaluations = 1000;  // run to convergence
  opt.feasibility_tolerance = 1e-9;
  opt.stall_feasibility_tolerance = 1e-9;
  const Eigen::Vector2d lo(-5.0, -5.0), hi(5.0, 5.0);
  const SqpResult r = solve_sqp(hs_like(), Eigen::Vector2d(-3.0, 4.0), lo, hi, opt);
  EXPECT_NEAR(r.x[0], 1.0, 1e-5) << r.status;
  EXPECT_NEAR(r.x[1], 1.0, 1e-5) << r.status;
  EXPECT_LE(r.max_violation, 1e-9) << r.status << " after " << r.evaluations;
  EXPECT_LE(r.evaluations, opt.max_evaluations);
  EXPECT_GE(r.evaluations, r.gradient_evaluations);
}

TEST(Sqp, ObeysTheBoxAndTheBudget) {
  // The same problem with the box x <= 0.5: the answer is on the parabola at
  // x = 0.5 (y = x^2 nearest to (2, 1) along x = 0.5 is y = 1 > 0.25: y = 1,
  // and x + y <= 2 holds), so (0.5, 1).
  SqpOptions opt;
  opt.max_evaluations = 200;
  opt.stall_evaluations = 1000;
  opt.feasibility_tolerance = 1e-9;
  opt.stall_feasibility_tolerance = 1e-9;
  const SqpResult r = solve_sqp(hs_like(), Eigen::Vector2d(0.0, 3.0), Eigen::Vector2d(-5.0, -5.0),
                                Eigen::Vector2d(0.5, 5.0), opt);
  EXPECT_NEAR(r.x[0], 0.5, 1e-6);
  EXPECT_NEAR(r.x[1], 1.0, 1e-5);
  opt.max_evaluations = 3;
  const SqpResult short_run = solve_sqp(hs_like(), Eigen::Vector2d(-3.0, 4.0), Eigen::Vector2d(-5.0, -5.0),
                                        Eigen::Vector2d(5.0, 5.0), opt);
  EXPECT_LE(short_run.evaluations, 3);
}

TEST(Sqp, InconsistentLinearisationFallsBackToTheLeastViolatingStep) {
  // c1 = x - 1 <= 0 and c2 = 2 - x <= 0 cannot both hold: the elastic QP
  // balances them at x = 1.5 (violation 0.5 each).
  SqpFunctions fn;
  auto eval = [](const Eigen::VectorXd& x, double& f, Eigen::VectorXd& c) {
    f = 0.01 * x[0] * x[0];
    c.resize(2);
    c << x[0] - 1.0, 2.0 - x[0];
  };
  fn.constraints = 2;
  fn.value = eval;
  fn.value_and_gradient = [eval](const Eigen::VectorXd& x, double& f, Eigen::VectorXd& g, Eigen::VectorXd& c,
                                 Eigen::Ref<RowMatrix> neg_jac) {
    eval(x, f, c);
    g = Eigen::VectorXd::Constant(1, 0.02 * x[0]);
    neg_jac << -1.0, 1.0;  // -J
  };
  SqpOptions opt;
  opt.max_evaluations = 50;
  const SqpResult r = solve_sqp(fn, Eigen::VectorXd::Constant(1, -4.0), Eigen::VectorXd::Constant(1, -10.0),
                                Eigen::VectorXd::Constant(1, 10.0), opt);
  EXPECT_NEAR(r.x[0], 1.5, 1e-3);
  EXPECT_NEAR(r.max_violation, 0.5, 1e-3);
}

TEST(Sqp, RowsOtherThanDeclaredAreRefusedNamingBothCounts) {
  SqpFunctions fn;
  fn.constraints = 3;  // the functions below give 2
  fn.value = [](const Eigen::VectorXd& x, double& f, Eigen::VectorXd& c) {
    f = x.squaredNorm();
    c = Eigen::VectorXd::Constant(2, -1.0);
  };
  fn.value_and_gradient = [](const Eigen::VectorXd& x, double& f, Eigen::VectorXd& g, Eigen::VectorXd& c,
                             Eigen::Ref<RowMatrix> neg_jac) {
    f = x.squaredNorm();
    g = 2.0 * x;
    c = Eigen::VectorXd::Constant(2, -1.0);
    neg_jac.setZero();
  };
  try {
    solve_sqp(fn, Eigen::Vector2d(-3.0, 4.0), Eigen::Vector2d(-5.0, -5.0), Eigen::Vector2d(5.0, 5.0));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("value_and_gradient() gave 2 constraint rows"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("constraints says 3"), std::string::npos) << e.what();
  }
}

TEST(Sqp, IsDeterministic) {
  SqpOptions opt;
  const SqpResult a = solve_sqp(hs_like(), Eigen::Vector2d(-3.0, 4.0), Eigen::Vector2d(-5.0, -5.0),
                                Eigen::Vector2d(5.0, 5.0), opt);
  const SqpResult b = solve_sqp(hs_like(), Eigen::Vector2d(-3.0, 4.0), Eigen::Vector2d(-5.0, -5.0),
                                Eigen::Vector2d(5.0, 5.0), opt);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_EQ(a.status, b.status);
}

}  // namespace
}  // namespace cafarm::planner
