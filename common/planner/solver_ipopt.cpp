// Ipopt 3.11 (Debian) on the transcribed planning NLP through its C++ TNLP, exact
// first derivatives from forward-mode AD, limited-memory Hessian.
// Traps of this Ipopt (../shared/spec/solver-notes.md): compile flags from pkg-config
// (-DHAVE_CSTDDEF), Initialize("") so no ./ipopt.opt is read, no wall-clock option,
// and NOT safe for two concurrent solves in one process -> a process-wide mutex.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#pragma GCC diagnostic pop

#include <chrono>
#include <mutex>

#include "planner/solver_internal.hpp"

namespace cafarm::planner {

namespace {

std::mutex& ipopt_mutex() {
  static std::mutex m;  // process-wide: Ipopt 3.11.9 + MUMPS is not re-entrant
  return m;
}

constexpr int kDefaultIterations = 200;

class PlannerTnlp final : public Ipopt::TNLP {
 public:
  PlannerTnlp(const PlanningProblem& p, const VecZ& start, int max_evaluations)
      : problem_(p), ev_(p), start_(start), x_(start), max_evaluations_(max_evaluations) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = kNumVariables;
    m = problem_.num_constraints();
    nnz_jac_g = n * m;  // dense
    nnz_h_lag = 0;      // limited-memory Hessian
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    for (Ipopt::Index i = 0; i < n; ++i) {
      x_l[i] = -1.0;
      x_u[i] = 1.0;
    }
    for (Ipopt::Index k = 0; k < m; ++k) {
      g_l[k] = -1e19;  // nlp_lower_bound_inf
      g_u[k] = 0.0;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    if (init_x)
      for (Ipopt::Index i = 0; i < n; ++i) x[i] = start_[i];
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj_value) override {
    ev_.evaluate(x);
    obj_value = ev_.cost;
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* grad_f) override {
    ev_.evaluate(x);
    for (Ipopt::Index i = 0; i < n; ++i) grad_f[i] = ev_.grad[i];
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) override {
    ev_.evaluate(x);
    for (Ipopt::Index k = 0; k < m; ++k) g[k] = ev_.c[k] * 0.01;  // fractions of the limits
    return true;
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      Ipopt::Index idx = 0;
      for (Ipopt::Index k = 0; k < m; ++k)
        for (Ipopt::Index i = 0; i < n; ++i) {
          iRow[idx] = k;
          jCol[idx] = i;
          ++idx;
        }
      return true;
    }
    ev_.evaluate(x);
    Ipopt::Index idx = 0;
    for (Ipopt::Index k = 0; k < m; ++k)
      for (Ipopt::Index i = 0; i < n; ++i) values[idx++] = ev_.jac(k, i) * 0.01;
    return true;
  }
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    return ev_.evaluations < max_evaluations_;  // deterministic budget in evaluations
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    for (Ipopt::Index i = 0; i < n; ++i) x_[i] = x[i];
    status_ = static_cast<int>(status);
  }

  const VecZ& x() const { return x_; }
  int status() const { return status_; }
  int evaluations() const { return ev_.evaluations; }
  int first_feasible_evaluation() const { return ev_.first_feasible_evaluation; }

 private:
  const PlanningProblem& problem_;
  GradientEvaluator ev_;
  VecZ start_, x_;
  int max_evaluations_;
  int status_ = -1;
};

class IpoptSolver final : public Solver {
 public:
  std::string name() const override { return "ipopt"; }

  PlanResult solve(const PlanningProblem& problem, const SolverBudget& budget,
                   const std::optional<Eigen::VectorXd>& initial_guess) const override {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    const VecZ start = initial_guess ? problem.zbar_from_xi(*initial_guess) : problem.initial_guess();
    const int max_iter = budget.max_iterations > 0 ? budget.max_iterations : kDefaultIterations;
    const int max_eval = budget.max_evaluations > 0 ? budget.max_evaluations : 4 * max_iter;
    Ipopt::SmartPtr<PlannerTnlp> nlp = new PlannerTnlp(problem, start, max_eval);
    int iterations = 0;
    int status = -1;
    {
      std::lock_guard<std::mutex> lock(ipopt_mutex());
      Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
      app->Options()->SetIntegerValue("print_level", 0);
      app->Options()->SetStringValue("sb", "yes");
      app->Options()->SetStringValue("hessian_approximation", "limited-memory");
      app->Options()->SetIntegerValue("max_iter", max_iter);
      app->Options()->SetNumericValue("tol", 1e-6);
      app->Options()->SetNumericValue("constr_viol_tol", 1e-4);
      app->Options()->SetNumericValue("acceptable_constr_viol_tol", 1e-3);
      if (initial_guess) {
        app->Options()->SetStringValue("warm_start_init_point", "yes");
        app->Options()->SetNumericValue("warm_start_bound_push", 1e-6);
        app->Options()->SetNumericValue("mu_init", 1e-3);
      }
      if (app->Initialize("") == Ipopt::Solve_Succeeded) {
        const Ipopt::ApplicationReturnStatus rc = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
        status = static_cast<int>(rc);
        if (Ipopt::IsValid(app->Statistics())) iterations = app->Statistics()->IterationCount();
      }
    }
    PlanResult r = finish_result(problem, nlp->status() >= -1 ? nlp->x() : start, name());
    r.evaluations = nlp->evaluations();
    r.gradient_evaluations = nlp->evaluations();
    r.stage1_evaluations = nlp->first_feasible_evaluation() > 0 ? nlp->first_feasible_evaluation() : r.evaluations;
    r.iterations = iterations;
    r.status = "ipopt rc " + std::to_string(status);
    r.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r.cpu_ms = thread_cpu_ms() - c0;
    return r;
  }
};

}  // namespace

std::unique_ptr<Solver> make_ipopt_solver() { return std::make_unique<IpoptSolver>(); }

}  // namespace cafarm::planner
