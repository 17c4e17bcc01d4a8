#pragma once
// Internals shared by the planner's solver implementations (not a public API).
#include <Eigen/Core>
#include <memory>
#include <string>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "planner/solver.hpp"

namespace cafarm::planner {

struct HookeJeevesStages {
  VecZ zbar = VecZ::Zero();
  int evaluations = 0;
  int stage1_evaluations = 0;
  int iterations = 0;
  std::string status;
};

// Two-stage Hooke-Jeeves (Problems 5.4.2 and 5.4.3). stage2_budget 0 skips stage 2.
HookeJeevesStages hooke_jeeves_two_stage(const PlanningProblem& problem, const HookeJeevesParams& p,
                                         const VecZ& start, int stage1_budget, int stage2_budget);

// The multi-start gradient solver: NLopt's SLSQP, or the project's own SQP (sqp.hpp).
std::unique_ptr<Solver> make_slsqp_solver(const HookeJeevesParams& hj, bool seed_with_hooke_jeeves, bool own_sqp);
std::unique_ptr<Solver> make_ipopt_solver();

// Forward-mode AD (Eigen AutoDiffScalar) of the one templated evaluation:
// constraint values and Jacobian, scaled cost and gradient. The derivative
// vector has one more entry than the 15 variables, always zero: 16 doubles
// are whole SIMD packets, so Eigen vectorises every derivative operation
// (with 15 it loops element by element). Every operation on derivatives is
// elementwise, so the 15 used entries are the same bits either way.
inline constexpr int kAdDerivatives = kNumVariables + 1;
using AdDerivatives = Eigen::Matrix<double, kAdDerivatives, 1>;
using AdScalar = Eigen::AutoDiffScalar<AdDerivatives>;

// The share of the scaled cost F-bar that is the intruder-invisibility running
// cost L3 (eq. 5.2.25-5.2.30). L3 is piecewise constant in the variables: its
// gradient is zero wherever it exists, and its jumps stall a gradient solver's
// line search, so the SQP's merit function leaves it out (the plans are still
// compared on the full cost).
inline double invisibility_share(const PlanningProblem& problem, double invisibility_term) {
  const PlannerParams& p = problem.params();
  return invisibility_term * p.cost_weights[kCostInvisibility] / p.cost_scales[kCostInvisibility];
}

class GradientEvaluator {
 public:
  explicit GradientEvaluator(const PlanningProblem& problem)
      : problem_(problem),
        m_(problem.num_constraints()),
        c_ad_(m_),
        c(m_) {}

  // Evaluates at zbar unless zbar equals the last point (cached).
  void evaluate(const double* zbar) {
    if (valid_ && std::equal(zbar, zbar + kNumVariables, last_.data())) return;
    AdScalar z[kNumVariables];
    for (int i = 0; i < kNumVariables; ++i) {
      z[i].value() = zbar[i];
      z[i].derivatives() = AdDerivatives::Unit(i);
    }
    AdScalar terms[kNumCostTerms];
    const AdScalar f = problem_.evaluate<AdScalar>(z, c_ad_.data(), terms);
    cost = f.value();
    smooth_cost = cost - invisibility_share(problem_, terms[kCostInvisibility].value());
    grad = f.derivatives().head<kNumVariables>();
    for (int k = 0; k < m_; ++k) c[k] = c_ad_[k].value();
    std::copy(zbar, zbar + kNumVariables, last_.data());
    valid_ = true;
    ++evaluations;
    note_feasibility(c.maxCoeff());
  }

  // Counts an evaluation made without derivatives elsewhere (c in percent).
  void count_value_evaluation(const Eigen::VectorXd& c_pct) {
    ++value_evaluations;
    note_feasibility(c_pct.maxCoeff());
  }

  int total_evaluations() const { return evaluations + value_evaluations; }

  // The constraint Jacobian at the last point, read where it is used (no copy).
  double jac(int row, int variable) const { return c_ad_[static_cast<std::size_t>(row)].derivatives()[variable]; }
  auto jac_row(int row) const {
    return c_ad_[static_cast<std::size_t>(row)].derivatives().template head<kNumVariables>().transpose();
  }

  const PlanningProblem& problem_;
  int m_;
  std::vector<AdScalar> c_ad_;
  Eigen::VectorXd c;
  double cost = 0.0;
  double smooth_cost = 0.0;  // cost without the piecewise-constant L3 share
  VecZ grad = VecZ::Zero();
  int evaluations = 0;        // with derivatives
  int value_evaluations = 0;  // counted through count_value_evaluation
  // 1-based index (over all evaluations) of the first point within the Table 5.3
  // feasible tolerance; -1 while none: the end of the "constraint satisfaction"
  // stage of Table 5.2.
  int first_feasible_evaluation = -1;

 private:
  void note_feasibility(double max_c_pct) {
    if (first_feasible_evaluation < 0 && max_c_pct <= problem_.params().feasible_tolerance_pct)
      first_feasible_evaluation = total_evaluations();
  }

  VecZ last_ = VecZ::Zero();
  bool valid_ = false;
};

}  // namespace cafarm::planner
