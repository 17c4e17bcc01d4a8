// docs/planner.md's case-set figures as a test (issue 32, item 2): the shipped
// case set (data/planner/cases.json, 200 cases, 190 non-critical) solved by the
// default solver `sqp` and by Hooke-Jeeves (Table C.1) gives the feasibility and
// evaluation counts the doc's table prints. Counts only, never times (those are
// the doc's measurements, not claims a test can hold). Deterministic: the
// budgets are evaluation counts. Time on 2 cores: about 5 s.
#include <gtest/gtest.h>

#include <cmath>

#include "planner/cases.hpp"
#include "planner/solver.hpp"

namespace cafarm::planner {
namespace {

struct Figures {
  const char* solver;
  double feasible_pct, feasible_noncritical_pct;  // the doc's rounded percentages
  int mean_evaluations, mean_stage1, mean_stage2;  // rounded, "86 (38 + 48)"
  double warm_feasible_pct;
};

// docs/planner.md, "Measured (2026-12-14, session 2: sqp)", columns feasible (all),
// feasible (non-critical), mean evaluations (stage 1 + stage 2), warm feasible.
constexpr Figures kDocumented[] = {
    {"sqp", 95.0, 100.0, 86, 38, 48, 95.0},
    {"hooke-jeeves", 73.0, 76.8, 2660, 1224, 1435, 76.0},
};

TEST(PlannerCaseSet, TheShippedSetGivesTheFiguresOfDocsPlanner) {
  const std::vector<PlannerCase> cases = load_case_set(default_case_set_path());
  for (const Figures& doc : kDocumented) {
    const SolverStats s = run_case_set(cases, *make_solver(doc.solver), PlannerParams{});
    SCOPED_TRACE(s.to_json());
    EXPECT_EQ(s.cases, 200) << doc.solver;
    EXPECT_EQ(s.noncritical_cases, 190) << doc.solver;
    // The doc prints one decimal: equal to it at that precision.
    EXPECT_NEAR(100.0 * s.feasible_rate, doc.feasible_pct, 0.05) << doc.solver;
    EXPECT_NEAR(100.0 * s.feasible_rate_noncritical, doc.feasible_noncritical_pct, 0.05) << doc.solver;
    EXPECT_NEAR(100.0 * s.warm_feasible_rate, doc.warm_feasible_pct, 0.05) << doc.solver;
    EXPECT_EQ(std::lround(s.mean_evaluations), doc.mean_evaluations) << doc.solver;
    EXPECT_EQ(std::lround(s.mean_stage1_evaluations), doc.mean_stage1) << doc.solver;
    EXPECT_EQ(std::lround(s.mean_stage2_evaluations), doc.mean_stage2) << doc.solver;
  }
}

}  // namespace
}  // namespace cafarm::planner
