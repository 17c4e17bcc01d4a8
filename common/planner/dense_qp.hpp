#pragma once
// A small dense, strictly convex quadratic programme solver for the planner's SQP
// (common/planner/sqp.hpp):
//
//   minimise   1/2 x' G x + a' x
//   subject to C x >= b          (m inequality rows)
//
// G symmetric positive definite (n x n, n about 16), m in the hundreds. The
// method is the dual active-set method of Goldfarb and Idnani (1983, "A
// numerically stable dual method for solving strictly convex quadratic
// programs", Math. Programming 27): start at the unconstrained minimum, add the
// most violated row, take primal / dual steps, drop rows whose multiplier would
// turn negative; the factorisation J = L^-T Q, R is kept by Givens rotations.
// It touches only the rows that become active, so a QP with hundreds of rows of
// which ten matter costs about ten passes of C x (n m flops each).
//
// Why not NLopt's SLSQP subproblem: measured on the planner (docs/planner.md),
// 85-97 % of SLSQP's time was its least-squares subproblem over all rows.
#include <Eigen/Core>
#include <limits>
#include <vector>

namespace cafarm::planner {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct QpResult {
  bool solved = false;            // optimal point found (false: infeasible or iteration limit)
  bool infeasible = false;        // the rows admit no point (the dual is unbounded)
  Eigen::VectorXd x;              // the minimiser (the last iterate when !solved)
  Eigen::VectorXd multipliers;    // m Lagrange multipliers, >= 0, zero for inactive rows
  std::vector<int> active;        // rows active at the solution
  int iterations = 0;             // rows added plus rows dropped
};

struct QpOptions {
  double feasibility_tolerance = 1e-9;  // a row with C_i x - b_i >= -tol is satisfied
  int max_iterations = 0;               // 0: 10 (n + m)
  // Rows whose slack at x = 0 (-b_i) exceeds this are checked only once the
  // others are satisfied, and join the search if then violated: the answer is
  // the same, the passes over C shorter (an SQP's far-inactive rows).
  double lazy_slack = std::numeric_limits<double>::infinity();
};

// G must be symmetric positive definite (checked by its Cholesky factorisation;
// solved = false when it fails).
QpResult solve_dense_qp(const Eigen::MatrixXd& G, const Eigen::VectorXd& a, const RowMatrix& C,
                        const Eigen::VectorXd& b, const QpOptions& options = {});

}  // namespace cafarm::planner
