// The gradient solvers' deterministic multi-start on the transcribed planning
// NLP, with one of two engines per start: NLopt LD_SLSQP
// (../shared/spec/solver-notes.md: dense SQP is cheap for n = 15; one nlopt_opt per
// solve, never shared) or the project's own SQP (sqp.hpp). Multi-start: the starts below are tried in a fixed order until the
// problem's own constraint check says feasible or the evaluation budget is spent.
#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "planner/solver_internal.hpp"
#include "planner/sqp.hpp"

namespace cafarm::planner {

namespace {

constexpr int kDefaultEvaluations = 600;      // total over all starts
constexpr int kPerStartEvaluations = 120;     // one SLSQP run
constexpr double kConstraintTolerance = 1e-4; // on c / 100, i.e. 0.01 % of a limit
constexpr double kFtolRel = 1e-6;
constexpr double kXtolRel = 1e-6;

struct Context {
  GradientEvaluator* ev;
  const std::vector<int>* rows;  // the constraint rows handed to SLSQP
  int calls = 0;
  double callback_ms = 0.0;  // time inside the evaluations (reported in status)
  // Stall stop (deterministic, counted in calls): once a point is feasible
  // (all rows <= kStallFeasiblePct) and the cost has not improved by a relative
  // kStallImprovement for kStallCalls calls, SLSQP is stopped; the best feasible
  // point seen is kept.
  nlopt_opt opt = nullptr;
  bool has_best = false;
  double best_cost = 0.0;
  VecZ best_x = VecZ::Zero();
  int stall = 0;
};

constexpr double kStallFeasiblePct = 0.5;
constexpr double kStallImprovement = 1e-3;
constexpr int kStallCalls = 5;

struct Timer {
  double& acc;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  ~Timer() { acc += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(); }
};

double objective(unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<Context*>(data);
  const Timer timer{ctx->callback_ms};
  ctx->ev->evaluate(x);
  ++ctx->calls;
  if (ctx->ev->c.maxCoeff() <= kStallFeasiblePct) {
    const double f = ctx->ev->cost;
    if (!ctx->has_best || f < ctx->best_cost - kStallImprovement * std::max(1.0, std::fabs(ctx->best_cost))) {
      ctx->stall = 0;
    } else if (++ctx->stall >= kStallCalls && ctx->opt != nullptr) {
      nlopt_force_stop(ctx->opt);
    }
    if (!ctx->has_best || f < ctx->best_cost) {
      ctx->has_best = true;
      ctx->best_cost = f;
      ctx->best_x = Eigen::Map<const VecZ>(x);
    }
  }
  if (grad != nullptr)
    for (unsigned i = 0; i < n; ++i) grad[i] = ctx->ev->grad[i];
  return ctx->ev->cost;
}

void constraints(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* ctx = static_cast<Context*>(data);
  const Timer timer{ctx->callback_ms};
  ctx->ev->evaluate(x);
  const std::vector<int>& rows = *ctx->rows;
  for (unsigned k = 0; k < m; ++k) result[k] = ctx->ev->c[rows[k]] * 0.01;
  if (grad != nullptr) {
    for (unsigned k = 0; k < m; ++k)
      for (unsigned i = 0; i < n; ++i) grad[k * n + i] = ctx->ev->jac(rows[k], i) * 0.01;
  }
}

// Starting points in physical z (eq. 5.3.19 with cylindrical final position).
std::vector<VecZ> fallback_starts(const PlanningProblem& pb) {
  const PlannerParams& P = pb.params();
  const VecZ lo = pb.lower(), hi = pb.upper();
  const double tf = P.horizon_s;
  const Vec3 v0 = pb.inputs().host.velocity_mps;
  const double V0 = std::clamp(v0.norm(), lo[0], hi[0]);
  const double chi0 = pb.initial_track();
  const double vs = P.vertical_speed_max_mps;
  auto base = [&]() {
    VecZ z = VecZ::Zero();
    z[0] = V0;
    z[1] = V0 * tf;
    z[14] = chi0;
    return z;
  };
  std::vector<VecZ> s;
  const double turn = 30.0 * units::deg;
  VecZ right = base();
  right[2] = 0.5 * turn;
  right[14] = chi0 + turn;
  VecZ left = base();
  left[2] = -0.5 * turn;
  left[14] = chi0 - turn;
  VecZ climb = base();
  climb[3] = -0.5 * vs * tf;
  VecZ descend = base();
  descend[3] = 0.5 * vs * tf;
  VecZ hard_right = base();
  hard_right[2] = turn;
  hard_right[14] = chi0 + 2.0 * turn;
  VecZ hard_left = base();
  hard_left[2] = -turn;
  hard_left[14] = chi0 - 2.0 * turn;
  s = {right, left, climb, descend, base(), hard_right, hard_left};
  for (VecZ& z : s) z = z.cwiseMax(lo).cwiseMin(hi);
  return s;
}

constexpr double kScreenMarginPct = 1e9;  // screening off: every variable row (see solve)
constexpr int kScreenRounds = 3;

// Rows to hand to SLSQP: `keep`, plus every row within the margin, plus all
// obstacle rows and the final row; never the rows of the first point that do
// not depend on the variables (all but the bank rate: eq. 5.3.14 fixes them).
std::vector<int> screen_rows(const PlanningProblem& pb, const Eigen::VectorXd& c, const std::vector<int>& keep) {
  const int m = pb.num_constraints();
  std::vector<char> use(m, 0);
  for (int k : keep) use[k] = 1;
  for (int k = 0; k < m; ++k) {
    const int type = k % kConstraintsPerPoint;
    if (k < kConstraintsPerPoint && type != kBankRateMax && type != kBankRateMin) continue;
    if (pb.is_obstacle_row(k) || c[k] > -kScreenMarginPct) use[k] = 1;
  }
  std::vector<int> rows;
  for (int k = 0; k < m; ++k)
    if (use[k]) rows.push_back(k);
  return rows;
}

nlopt_result run_slsqp(Context& ctx, VecZ& x, int max_evaluations) {
  nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, kNumVariables);
  const std::vector<double> lb(kNumVariables, -1.0), ub(kNumVariables, 1.0);
  nlopt_set_lower_bounds(opt, lb.data());
  nlopt_set_upper_bounds(opt, ub.data());
  nlopt_set_min_objective(opt, objective, &ctx);
  const std::vector<double> tol(ctx.rows->size(), kConstraintTolerance);
  nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(ctx.rows->size()), constraints, &ctx, tol.data());
  nlopt_set_maxeval(opt, max_evaluations);
  nlopt_set_ftol_rel(opt, kFtolRel);
  nlopt_set_xtol_rel(opt, kXtolRel);
  ctx.opt = opt;
  double fmin = 0.0;
  const nlopt_result rc = nlopt_optimize(opt, x.data(), &fmin);
  nlopt_destroy(opt);
  ctx.opt = nullptr;
  x = x.cwiseMax(-1.0).cwiseMin(1.0);
  if (ctx.has_best) {
    ctx.ev->evaluate(x.data());
    if (ctx.ev->c.maxCoeff() > kStallFeasiblePct || ctx.ev->cost > ctx.best_cost) x = ctx.best_x;
  }
  return rc;
}

// One run of the project's own SQP (sqp.hpp) on the same rows, scaling and
// stopping rules as run_slsqp. Returns its status text.
std::string run_own_sqp(GradientEvaluator& ev, const std::vector<int>& rows, VecZ& x, int max_evaluations,
                        bool warm, int& iterations) {
  const PlanningProblem& pb = ev.problem_;
  Eigen::VectorXd c_full(pb.num_constraints());
  const int m = static_cast<int>(rows.size());
  SqpFunctions fn;
  fn.value = [&](const Eigen::VectorXd& z, double& f, Eigen::VectorXd& c) {
    double terms[kNumCostTerms];
    f = pb.evaluate<double>(z.data(), c_full.data(), terms);
    f -= invisibility_share(pb, terms[kCostInvisibility]);
    c.resize(m);
    for (int k = 0; k < m; ++k) c[k] = c_full[rows[k]] * 0.01;
    ev.count_value_evaluation(c_full);
  };
  fn.constraints = m;
  fn.value_and_gradient = [&](const Eigen::VectorXd& z, double& f, Eigen::VectorXd& g, Eigen::VectorXd& c,
                              Eigen::Ref<RowMatrix> neg_jac) {
    ev.evaluate(z.data());
    f = ev.smooth_cost;
    g = ev.grad;
    // Rows of kNumVariables known at compile time: Eigen copies them in whole packets.
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kNumVariables, Eigen::RowMajor>, 0, Eigen::OuterStride<>> out(
        neg_jac.data(), m, kNumVariables, Eigen::OuterStride<>(neg_jac.outerStride()));
    for (int k = 0; k < m; ++k) {
      c[k] = ev.c[rows[k]] * 0.01;
      out.row(k) = ev.jac_row(rows[k]) * -0.01;  // -(J 0.01), the same bits
    }
  };
  SqpOptions opt;
  opt.max_evaluations = max_evaluations;
  opt.feasibility_tolerance = kConstraintTolerance;
  opt.stall_evaluations = kStallCalls;
  opt.stall_feasibility_tolerance = kStallFeasiblePct * 0.01;
  opt.scale_initial_hessian = warm;
  opt.stall_improvement_rel = kStallImprovement;
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(kNumVariables, -1.0);
  const Eigen::VectorXd hi = Eigen::VectorXd::Constant(kNumVariables, 1.0);
  const SqpResult r = solve_sqp(fn, Eigen::VectorXd(x), lo, hi, opt);
  x = r.x;
  iterations += r.iterations;
  return r.status + " after " + std::to_string(r.iterations) + " QPs";
}

bool better(const PlanResult& a, const PlanResult& b) {
  if (a.feasible() != b.feasible()) return a.feasible();
  if (a.feasible()) return a.cost < b.cost;
  return a.constraints.max_violation_pct < b.constraints.max_violation_pct;
}

class SlsqpSolver final : public Solver {
 public:
  SlsqpSolver(const HookeJeevesParams& hj, bool seed, bool own_sqp) : hj_(hj), seed_(seed), own_sqp_(own_sqp) {}
  std::string name() const override {
    if (own_sqp_) return seed_ ? "hj-sqp" : "sqp";
    return seed_ ? "hj-slsqp" : "slsqp";
  }

  PlanResult solve(const PlanningProblem& problem, const SolverBudget& budget,
                   const std::optional<Eigen::VectorXd>& initial_guess) const override {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    const int total_budget = budget.max_evaluations > 0 ? budget.max_evaluations : kDefaultEvaluations;
    const int per_start = budget.max_iterations > 0 ? budget.max_iterations : kPerStartEvaluations;
    GradientEvaluator ev(problem);
    int evaluations = 0, calls = 0, starts_used = 0;
    std::string own_status;
    double callback_ms = 0.0;
    std::vector<VecZ> starts;
    starts.push_back(initial_guess ? problem.zbar_from_xi(*initial_guess) : problem.initial_guess());
    if (seed_) {
      const HookeJeevesStages st =
          hooke_jeeves_two_stage(problem, hj_, starts.front(), hj_.stage1_max_evaluations, 0);
      evaluations += st.evaluations;
      starts.front() = st.zbar;
    }
    for (const VecZ& z : fallback_starts(problem)) starts.push_back(problem.scale(z));

    // Rows of the first point that no variable changes (eq. 5.3.14): if one is
    // violated no start can make the plan feasible, so only the first start runs.
    const Eigen::VectorXd c_start = problem.constraints(starts.front());
    bool initially_infeasible = false;
    for (int k = 0; k < kConstraintsPerPoint; ++k)
      if (k != kBankRateMax && k != kBankRateMin) initially_infeasible |= c_start[k] > problem.params().feasible_tolerance_pct;

    std::optional<PlanResult> best;
    std::string status;
    for (const VecZ& start : starts) {
      if (best && initially_infeasible) break;
      const int remaining = total_budget - ev.total_evaluations();  // the seed's evaluations are not charged
      if (remaining <= 0) break;
      ++starts_used;
      // Row selection: SLSQP gets every row except the first point's constant
      // rows (screen_rows). A screening margin (rows near activity only) is
      // supported but off: with a 30 % margin feasibility fell from 100 % to 84 %
      // of the non-critical cases on 40 cases. Rows violated outside the set would
      // be added and SLSQP restarted. The result is always re-checked on all rows.
      VecZ xcur = start;
      std::vector<int> rows = screen_rows(problem, problem.constraints(xcur), {});
      nlopt_result rc = NLOPT_FAILURE;
      for (int round = 0; round < kScreenRounds; ++round) {
        const int left = total_budget - ev.total_evaluations();
        if (left <= 0) break;
        if (own_sqp_) {
          const std::string st = run_own_sqp(ev, rows, xcur, std::min(left, per_start), initial_guess && starts_used == 1, calls);
          own_status = st;
          rc = NLOPT_SUCCESS;
        } else {
          Context ctx{&ev, &rows};
          rc = run_slsqp(ctx, xcur, std::min(left, per_start));
          calls += ctx.calls;
          callback_ms += ctx.callback_ms;
        }
        const Eigen::VectorXd c = problem.constraints(xcur);
        std::vector<char> in_set(c.size(), 0);
        for (int k : rows) in_set[k] = 1;
        bool violated_outside = false;
        for (int k = kConstraintsPerPoint; k < c.size(); ++k) violated_outside |= !in_set[k] && c[k] > 0.0;
        if (!violated_outside) break;
        rows = screen_rows(problem, c, rows);
      }
      std::vector<double> x(xcur.data(), xcur.data() + kNumVariables);
      VecZ zb = Eigen::Map<const VecZ>(x.data());
      zb = zb.cwiseMax(-1.0).cwiseMin(1.0);
      PlanResult r = finish_result(problem, zb, name());
      status = own_sqp_ ? own_status + " at start " + std::to_string(starts_used)
                        : "nlopt rc " + std::to_string(static_cast<int>(rc)) + " at start " + std::to_string(starts_used);
      r.status = status;
      if (!best || better(r, *best)) best = std::move(r);
      if (best->feasible()) break;
    }
    if (!best) best = finish_result(problem, starts.front(), name());
    best->evaluations = evaluations + ev.total_evaluations();
    best->gradient_evaluations = ev.evaluations;
    // Table 5.2's stages: the Hooke-Jeeves seed is the constraint satisfaction
    // stage; without it, the evaluations up to the first feasible point.
    best->stage1_evaluations =
        seed_ ? evaluations : (ev.first_feasible_evaluation > 0 ? ev.first_feasible_evaluation : ev.total_evaluations());
    best->iterations = calls;
    if (!own_sqp_) best->status += ", " + std::to_string(callback_ms) + " ms in evaluations";
    best->wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    best->cpu_ms = thread_cpu_ms() - c0;
    return *best;
  }

 private:
  HookeJeevesParams hj_;
  bool seed_;
  bool own_sqp_;
};

}  // namespace

std::unique_ptr<Solver> make_slsqp_solver(const HookeJeevesParams& hj, bool seed_with_hooke_jeeves, bool own_sqp) {
  return std::make_unique<SlsqpSolver>(hj, seed_with_hooke_jeeves, own_sqp);
}

}  // namespace cafarm::planner
