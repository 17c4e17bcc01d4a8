#pragma once
// Planner case set, per-solver statistics and the JSON in/out of one case.
//
// The shipped set data/planner/cases.json is generate_case_set(kCaseSetSeed, 200):
// the rule is documented in docs/planner.md and in cases.cpp. A test checks that the
// file and the generator agree.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "planner/solver.hpp"

namespace cafarm::planner {

inline constexpr std::uint64_t kCaseSetSeed = 20140501;
inline constexpr int kCaseSetSize = 200;

struct PlannerCase {
  int id = 0;
  std::string kind;          // head_on, crossing, overtaking, converging_climb, random
  PlanningInputs inputs;
  // Geometry at the planning instant (linear projection, eq. 3.6.6-3.6.8).
  double tcpa_s = 0.0;       // linear time to CPA
  double hmd_ft = 0.0;       // linear horizontal miss distance
  double vmd_ft = 0.0;       // linear vertical miss distance
  double range_h_ft = 0.0;   // current horizontal range
  double range_v_ft = 0.0;   // current vertical range
  bool critical = false;     // eq. 5.5.1 (see is_critical)
};

// eq. 5.5.1: t_clin < 3 s, or (horizontal < 710 ft and vertical < 140 ft). The
// distances are read as the CURRENT horizontal and vertical ranges (the host is
// already at the protected volume sqrt(2) x (500 ft, 100 ft)); see
// docs/assumptions/planner.md.
bool is_critical(double tcpa_s, double range_h_ft, double range_v_ft);

// §5.5.1: the planner is tested without initial infeasibility. A host state
// whose first collocation point violates a limit that no variable can change
// is made level and wings level at the same track, its speed clamped into
// [V_min, V_max]. Returns whether it changed anything.
bool initially_feasible(const PlanningInputs& in, const PlannerParams& p);
bool remove_initial_infeasibility(PlanningInputs& in, const PlannerParams& p);

// Fills the geometry fields of c from c.inputs.
void compute_case_geometry(PlannerCase& c);

std::vector<PlannerCase> generate_case_set(std::uint64_t seed = kCaseSetSeed, int count = kCaseSetSize,
                                           const PlannerParams& params = {});
std::string case_set_to_json(const std::vector<PlannerCase>& cases);
std::vector<PlannerCase> case_set_from_json(const std::string& json);
std::vector<PlannerCase> load_case_set(const std::string& path);
std::string default_case_set_path();  // data_path("planner/cases.json") (core/data_dir.hpp)

// One case of a run_case_set: what the cold solve and the warm re-plan gave.
struct CaseRecord {
  int id = 0;
  bool critical = false;
  ResultClass result_class = ResultClass::both_infeasible;
  int evaluations = 0;
  int stage1_evaluations = 0;  // PlanResult::stage1_evaluations
  double wall_ms = 0.0, cpu_ms = 0.0;
  std::string status;     // the solver's informational status of the cold solve
  bool warm_run = false;  // the warm fields are set
  ResultClass warm_class = ResultClass::both_infeasible;
  int warm_evaluations = 0;
  double warm_wall_ms = 0.0, warm_cpu_ms = 0.0;
};

struct SolverStats {
  std::string solver;
  int cases = 0;
  int noncritical_cases = 0;
  double feasible_rate = 0.0;              // over all cases
  double feasible_rate_noncritical = 0.0;  // over non-critical cases (Table 5.1 last column)
  double p50_ms = 0.0, p95_ms = 0.0, max_ms = 0.0;
  double mean_evaluations = 0.0;
  // Table 5.2: mean evaluations of the constraint satisfaction stage and of the
  // cost minimisation stage (PlanResult::stage1_evaluations), mean plan time.
  double mean_stage1_evaluations = 0.0, mean_stage2_evaluations = 0.0;
  double mean_ms = 0.0;
  // Re-planning 0.5 s later from the previous plan shifted by 0.5 s.
  double warm_p50_ms = 0.0, warm_max_ms = 0.0, warm_feasible_rate = 0.0;
  // The same from the thread CPU time (closer to an unloaded core on a busy machine).
  double cpu_p50_ms = 0.0, cpu_p95_ms = 0.0, cpu_max_ms = 0.0, warm_cpu_p50_ms = 0.0, warm_cpu_max_ms = 0.0;
  std::array<int, 5> class_counts{};       // by ResultClass (Table 5.3)
  std::vector<CaseRecord> per_case;        // in case order
  std::string to_json() const;             // the summary (without per_case)
  std::string per_case_csv() const;        // one row per case, with a header
};

// Runs every case cold, then (warm) re-plans dt later. Single-threaded.
// on_case, when given, is called after each case with (cases done, cases).
SolverStats run_case_set(const std::vector<PlannerCase>& cases, const Solver& solver, const PlannerParams& params,
                         const SolverBudget& budget = {}, bool warm = true, double warm_dt_s = 0.5,
                         const std::function<void(std::size_t, std::size_t)>& on_case = {});

// One case as JSON in, the plan as JSON out (for `cafarm plan`). Input keys:
//   host {position_m[3], velocity_mps[3], acceleration_mps2[3] (optional: from bank_deg,
//   default 0), airspeed_mps (optional: |velocity|)}, intruder {position_m, velocity_mps},
//   route {point_m, velocity_mps} (optional: the host's straight continuation),
//   solver (default "sqp"), budget {max_evaluations, max_iterations} (optional),
//   initial_guess [15] (optional, eq. 5.3.19), params {horizon_s, collocation_points} (optional).
// Output: solver, class, feasible, violations, cost, counts, wall_ms, critical,
//   worst_constraint {row, name, t_s}, status, constraint_vector_pct[17 N + 1],
//   xi[15], trajectory [{t_s, position_m, velocity_mps}].
// Throws std::invalid_argument with a readable message on bad input.
std::string plan_case_json(const std::string& json_in);

}  // namespace cafarm::planner
