#include "planner/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <stdexcept>

#include "planner/hooke_jeeves.hpp"
#include "planner/solver_internal.hpp"

namespace cafarm::planner {

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

PlanResult finish_result(const PlanningProblem& problem, const VecZ& zbar, std::string solver_name) {
  PlanResult r;
  r.solver = std::move(solver_name);
  r.zbar = zbar;
  // Constraints and cost from one evaluation (the constraint rows do not depend on whether the cost is asked for).
  r.constraint_vector.resize(problem.num_constraints());
  double terms[kNumCostTerms];
  r.cost = problem.evaluate<double>(zbar.data(), r.constraint_vector.data(), terms);
  r.constraints = problem.summarize(r.constraint_vector);
  r.result_class = problem.classify(r.constraints);
  r.xi = problem.xi_from_z(problem.unscale(zbar));
  r.min_volume_ratio = problem.min_volume_ratio(zbar, 0.1);
  return r;
}

namespace {

class HookeJeevesSolver final : public Solver {
 public:
  explicit HookeJeevesSolver(const HookeJeevesParams& p) : p_(p) {}
  std::string name() const override { return "hooke-jeeves"; }

  PlanResult solve(const PlanningProblem& problem, const SolverBudget& budget,
                   const std::optional<Eigen::VectorXd>& initial_guess) const override {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_ms();
    const VecZ start = initial_guess ? problem.zbar_from_xi(*initial_guess) : problem.initial_guess();
    int stage1_budget = p_.stage1_max_evaluations, stage2_budget = p_.stage2_max_evaluations;
    if (budget.max_evaluations > 0) {
      // Keep the thesis's 2:1 split of the total budget.
      const double total = p_.stage1_max_evaluations + p_.stage2_max_evaluations;
      stage1_budget = static_cast<int>(budget.max_evaluations * p_.stage1_max_evaluations / total);
      stage2_budget = budget.max_evaluations - stage1_budget;
    }
    HookeJeevesStages st = hooke_jeeves_two_stage(problem, p_, start, stage1_budget, stage2_budget);
    PlanResult r = finish_result(problem, st.zbar, name());
    r.evaluations = st.evaluations;
    r.stage1_evaluations = st.stage1_evaluations;
    r.iterations = st.iterations;
    r.status = st.status;
    r.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r.cpu_ms = thread_cpu_ms() - c0;
    return r;
  }

 private:
  HookeJeevesParams p_;
};

}  // namespace

HookeJeevesStages hooke_jeeves_two_stage(const PlanningProblem& problem, const HookeJeevesParams& p,
                                         const VecZ& start, int stage1_budget, int stage2_budget) {
  HookeJeevesOptions o;
  o.step_sizes = hooke_jeeves_steps(p.step_base, p.step_count);
  o.directions = Eigen::Map<const Eigen::VectorXd>(p.directions.data(), kNumVariables);
  o.objective_tolerance = p.objective_tolerance;
  o.objective_target = p.objective_target;
  o.lower = Eigen::VectorXd::Constant(kNumVariables, -1.0);
  o.upper = Eigen::VectorXd::Constant(kNumVariables, 1.0);
  Eigen::VectorXd c(problem.num_constraints());
  // Stage 1 (Problem 5.4.2): squared constraint violation.
  Objective f1 = [&](const Eigen::VectorXd& x) {
    problem.evaluate<double>(x.data(), c.data(), nullptr);
    return c.cwiseMax(0.0).squaredNorm();
  };
  o.max_evaluations = stage1_budget;
  const HookeJeevesResult r1 = hooke_jeeves(f1, start, o);
  HookeJeevesStages st;
  st.zbar = r1.x;
  st.evaluations = r1.evaluations;
  st.stage1_evaluations = r1.evaluations;
  st.iterations = r1.step_sizes_used;
  st.status = "stage1 flag " + std::to_string(static_cast<int>(r1.flag));
  if (stage2_budget <= 0) return st;
  // Stage 2 (Problem 5.4.3): cost plus squared 2-norm penalty.
  const double rho = problem.params().penalty_rho, kappa = problem.params().penalty_kappa;
  double terms[kNumCostTerms];
  Objective f2 = [&](const Eigen::VectorXd& x) {
    const double cost = problem.evaluate<double>(x.data(), c.data(), terms);
    return cost + rho * (kappa * c.cwiseMax(0.0)).squaredNorm();
  };
  o.max_evaluations = stage2_budget;
  const HookeJeevesResult r2 = hooke_jeeves(f2, r1.x, o);
  st.zbar = r2.x;
  st.evaluations += r2.evaluations;
  st.iterations += r2.step_sizes_used;
  st.status += ", stage2 flag " + std::to_string(static_cast<int>(r2.flag));
  return st;
}

std::unique_ptr<Solver> make_solver(const std::string& name, const HookeJeevesParams& hj) {
  if (name == "hooke-jeeves") return std::make_unique<HookeJeevesSolver>(hj);
  if (name == "slsqp") return make_slsqp_solver(hj, false, false);
  if (name == "hj-slsqp") return make_slsqp_solver(hj, true, false);
  if (name == "sqp") return make_slsqp_solver(hj, false, true);
  if (name == "hj-sqp") return make_slsqp_solver(hj, true, true);
  if (name == "ipopt") return make_ipopt_solver();
  throw std::invalid_argument("planner: unknown solver '" + name + "' (hooke-jeeves, slsqp, hj-slsqp, sqp, hj-sqp, ipopt)");
}

std::vector<std::string> solver_names() { return {"sqp", "hj-sqp", "slsqp", "hj-slsqp", "hooke-jeeves", "ipopt"}; }

Eigen::VectorXd shift_plan(const PlanResult& previous, const PlanningProblem& previous_problem,
                           const PlanningProblem& next_problem, double dt_s) {
  const VecZ z = previous_problem.unscale(previous.zbar);
  const Eigen::VectorXd& xi = previous.xi;
  const double gf = z[13], cf = z[14], vf = z[0];
  const Vec3 vel_f(vf * std::cos(gf) * std::cos(cf), vf * std::cos(gf) * std::sin(cf), -vf * std::sin(gf));
  const Vec3 acc_f(xi[10], xi[11], xi[12]);
  // Final point dt beyond the old horizon (constant-acceleration extrapolation),
  // re-expressed about the new origin.
  const Vec3 pf_old(xi[1], xi[2], xi[3]);
  const Vec3 pf = pf_old + vel_f * dt_s + 0.5 * acc_f * dt_s * dt_s + previous_problem.inputs().host.position_m -
                  next_problem.inputs().host.position_m;
  // Initial jerk: the old plan's jerk at dt.
  // sample()'s second point: at dt, or at the horizon when dt is the horizon within 1e-9.
  const bool beyond = std::floor(previous_problem.params().horizon_s / dt_s + 1e-9) < 1;
  const Vec3 j0 = beyond ? Vec3(xi[7], xi[8], xi[9])
                         : previous_problem.sample_at(previous.zbar, std::min(previous_problem.params().horizon_s, dt_s)).jerk_mps3;
  Eigen::VectorXd out = xi;
  out[1] = pf.x();
  out[2] = pf.y();
  out[3] = pf.z();
  out[7] = j0.x();
  out[8] = j0.y();
  out[9] = j0.z();
  return out;
}

PlanningInputs advance_inputs(const PlanResult& plan, const PlanningProblem& problem, double dt_s) {
  PlanningInputs in = problem.inputs();
  // sample()'s second point (its first when dt is beyond the horizon).
  const bool beyond = std::floor(problem.params().horizon_s / dt_s + 1e-9) < 1;
  const TrajectorySample at = problem.sample_at(plan.zbar, beyond ? 0.0 : std::min(problem.params().horizon_s, dt_s));
  in.host.position_m = at.position_m;
  in.host.velocity_mps = at.velocity_mps;
  in.host.acceleration_mps2 = at.acceleration_mps2;
  in.host.airspeed_mps = at.velocity_mps.norm();  // no wind
  in.intruder.position_m += in.intruder.velocity_mps * dt_s;
  in.route.point_m += in.route.velocity_mps * dt_s;  // p_rou(t) keeps its time origin
  return in;
}

}  // namespace cafarm::planner
