// `cafarm plan` and `cafarm bench planner`: the trajectory planner (thesis
// Chapter 5) on one case, or on the shipped case set with every solver.
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "progress.hpp"
#include "planner/cases.hpp"
#include "planner/solver.hpp"
#include "sim/planner_cases.hpp"

namespace cafarm::cli {

void add_planner_commands(CLI::App& app) {
  CLI::App* plan = app.add_subcommand(
      "plan",
      "Plan one avoidance trajectory. Reads one case as JSON on stdin (host state, intruder\n"
      "estimate, optional route, solver, budget, initial guess, parameters: see\n"
      "docs/planner.md) and prints the trajectory, its class (Table 5.3) and its constraint\n"
      "summary as JSON.\n"
      "Example:\n"
      "  echo '{\"host\": {\"position_m\": [0,0,-2500], \"velocity_mps\": [100,0,0]},\n"
      "         \"intruder\": {\"position_m\": [4000,0,-2500], \"velocity_mps\": [-90,0,0]}}' | cafarm plan");
  plan->callback([] {
    const std::string input{std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>()};
    std::cout << planner::plan_case_json(input) << "\n";
  });

  auto sweep_file = std::make_shared<std::string>();
  auto out_file = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(1);
  CLI::App* collect = app.add_subcommand(
      "planner-cases",
      "Collect the planner's stand-alone test cases of thesis §5.5.1: run a sweep in process\n"
      "and, for every encounter where the logic alerted and still ended in an NMAC, write the\n"
      "planner inputs at its first alert (initial infeasibility removed) as a case set.\n"
      "Example:\n"
      "  cafarm planner-cases examples/thesis/noise-baseline.toml --out nmac-cases.json --threads 2\n"
      "  cafarm bench planner --cases nmac-cases.json");
  collect->add_option("sweep", *sweep_file, "Sweep file (TOML)")->required()->check(CLI::ExistingFile);
  collect->add_option("--out", *out_file, "Case set to write (JSON)")->required();
  collect->add_option("--threads", *threads, "Threads for the sweep, 1..256")->check(CLI::Range(1, 256));
  collect->callback([sweep_file, out_file, threads] {
    const Sweep sweep = load_sweep(*sweep_file);
    InProcessOptions options;
    options.threads = *threads;
    const auto cases = first_alert_cases(sweep, run_sweep_in_process(sweep, options));
    std::ofstream out(*out_file, std::ios::binary);
    if (!out) throw std::runtime_error(*out_file + ": cannot write");
    out << planner::case_set_to_json(cases) << "\n";
    int critical = 0;
    for (const auto& c : cases) critical += c.critical;
    std::printf("%zu cases (%d critical by eq. 5.5.1) written to %s\n", cases.size(), critical, out_file->c_str());
  });

  CLI::App* bench = app.add_subcommand("bench", "Benchmarks that print their figures");
  bench->require_subcommand(1);
  auto cases_file = std::make_shared<std::string>();  // empty: the data directory's (looked up when run)
  auto solvers = std::make_shared<std::vector<std::string>>();
  auto json = std::make_shared<bool>(false);
  auto cold_only = std::make_shared<bool>(false);
  auto per_case_file = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  auto budget = std::make_shared<planner::SolverBudget>();
  CLI::App* bench_planner = bench->add_subcommand(
      "planner",
      "Run every solver on a planner case set (cold starts as in thesis §5.5, then warm\n"
      "re-plans 0.5 s later from the previous plan shifted by 0.5 s), one core.\n"
      "Example:\n"
      "  cafarm bench planner --json");
  bench_planner->add_option("--cases", *cases_file, "Case set (JSON; default: planner/cases.json in the data directory, see --version)")
      ->check(CLI::ExistingFile);
  bench_planner->add_option("--solver", *solvers, "Solver(s) to run (default: all)");
  bench_planner->add_flag("--json", *json, "Print {\"solvers\": [...]}");
  bench_planner->add_flag("--cold-only", *cold_only, "Skip the warm re-plans");
  bench_planner->add_flag("--quiet", *quiet,
                          "No progress line on stderr (otherwise: updated in place on a terminal, a line every 10 s elsewhere)");
  bench_planner->add_option("--per-case", *per_case_file,
                            "Also write one CSV row per case and solver (class, evaluations, times) to FILE");
  bench_planner
      ->add_option("--max-evaluations", budget->max_evaluations,
                   "Evaluation budget per solve (default: the solver's own; docs/planner.md)")
      ->check(CLI::Range(1, 1000000));
  bench_planner
      ->add_option("--max-iterations", budget->max_iterations,
                   "Iteration budget per solve; for slsqp / sqp the evaluations per start (default: the solver's own)")
      ->check(CLI::Range(1, 1000000));
  bench_planner->callback([cases_file, solvers, json, cold_only, per_case_file, quiet, budget] {
    if (cases_file->empty()) *cases_file = planner::default_case_set_path();
    const auto cases = planner::load_case_set(*cases_file);
    const std::vector<std::string> names = solvers->empty() ? planner::solver_names() : *solvers;
    nlohmann::json out{{"cases_file", *cases_file}, {"solvers", nlohmann::json::array()}};
    std::ofstream per_case;
    if (!per_case_file->empty()) {
      per_case.open(*per_case_file);
      if (!per_case) throw std::runtime_error("--per-case: cannot write " + *per_case_file);
    }
    bool header = true;
    for (const auto& name : names) {
      const auto solver = planner::make_solver(name);
      ProgressLine progress("bench planner " + name, "cases", *quiet);
      const planner::SolverStats stats =
          planner::run_case_set(cases, *solver, planner::PlannerParams{}, *budget, !*cold_only, 0.5,
                                [&progress](std::size_t done, std::size_t total) { progress.update(done, total); });
      progress.finish(cases.size());
      if (per_case.is_open()) {
        std::string csv = stats.per_case_csv();
        if (!header) csv.erase(0, csv.find('\n') + 1);
        header = false;
        per_case << csv;
      }
      if (*json) {
        out["solvers"].push_back(nlohmann::json::parse(stats.to_json()));
      } else {
        std::printf("%-14s cases %4d  feasible %6.2f%% (non-critical %6.2f%%)  p50 %7.2f ms  p95 %7.2f ms  max %8.2f ms"
                    "  evals %7.1f  warm p50 %6.2f ms  warm feasible %6.2f%%\n",
                    stats.solver.c_str(), stats.cases, 100 * stats.feasible_rate, 100 * stats.feasible_rate_noncritical,
                    stats.p50_ms, stats.p95_ms, stats.max_ms, stats.mean_evaluations, stats.warm_p50_ms,
                    100 * stats.warm_feasible_rate);
        std::fflush(stdout);
      }
    }
    if (*json) std::cout << out.dump(2) << "\n";
  });
}

}  // namespace cafarm::cli
