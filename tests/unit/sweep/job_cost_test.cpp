// The cost model of the ETAs (sweep/job_cost.hpp: the coordinator's and `simulate`'s): analytic
// cases, no processes.
#include <gtest/gtest.h>

#include "sweep/job_cost.hpp"

namespace cafarm {
namespace {

// A sweep of that many conditions, logics and encounters (all the model reads of it).
Sweep shape(std::size_t conditions, std::size_t logics, std::uint64_t encounters) {
  Sweep sweep;
  sweep.conditions.resize(conditions);
  sweep.logics.resize(logics);
  sweep.encounter_count = encounters;
  return sweep;
}

// 2 conditions x 2 logics x 10 encounters: groups 0..3, job = group * 10 + i.
TEST(JobCostModel, NothingObservedMeansNoEstimate) {
  JobCostModel m(shape(2, 2, 10));
  for (std::uint64_t j = 0; j < 40; ++j) m.add_remaining(j);
  EXPECT_FALSE(m.expected_s(0));
  EXPECT_FALSE(m.remaining_busy_s());
  EXPECT_FALSE(m.eta_s(5.0));
  EXPECT_EQ(m.group_of(39), 3u);
}

TEST(JobCostModel, EachGroupAtItsOwnCostThenItsLogicsThenTheMean) {
  JobCostModel m(shape(2, 2, 10));
  for (std::uint64_t j = 0; j < 40; ++j) m.add_remaining(j);
  // Condition 0: logic 0 costs 1 ms, logic 1 costs 30 ms (group 1 = jobs 10..19).
  for (std::uint64_t j = 0; j < 10; ++j) m.observe(j, 0.001);
  m.observe(10, 0.030);
  m.observe(11, 0.030);
  EXPECT_DOUBLE_EQ(*m.expected_s(0), 0.001);
  EXPECT_DOUBLE_EQ(*m.expected_s(1), 0.030);
  // Condition 1 unobserved: each logic at its cost under condition 0.
  EXPECT_DOUBLE_EQ(*m.expected_s(2), 0.001);
  EXPECT_DOUBLE_EQ(*m.expected_s(3), 0.030);
  // What batch sizes follow: a group's own cost only, nothing for a group not run yet.
  EXPECT_DOUBLE_EQ(*m.observed_s(0), 0.001);
  EXPECT_DOUBLE_EQ(*m.observed_s(1), 0.030);
  EXPECT_FALSE(m.observed_s(2));
  EXPECT_FALSE(m.observed_s(3));
  // Remaining: 8 of group 1, 10 of group 2, 10 of group 3.
  EXPECT_NEAR(*m.remaining_busy_s(), 8 * 0.030 + 10 * 0.001 + 10 * 0.030, 1e-12);
  // 0.07 s of busy time observed in 0.035 s of wall time (two workers): the ETA halves the busy time.
  EXPECT_NEAR(*m.eta_s(0.035), (8 * 0.030 + 10 * 0.001 + 10 * 0.030) / 2.0, 1e-12);
}

TEST(JobCostModel, AnUnseenLogicTakesTheMeanOfEveryObservedJob) {
  JobCostModel m(shape(1, 2, 4));
  for (std::uint64_t j = 0; j < 8; ++j) m.add_remaining(j);
  m.observe(0, 0.002);
  m.observe(1, 0.004);
  EXPECT_DOUBLE_EQ(*m.expected_s(1), 0.003);  // logic 1 never ran: the overall mean
  EXPECT_NEAR(*m.remaining_busy_s(), 2 * 0.003 + 4 * 0.003, 1e-15);
  // Recorded without a cost: it leaves the remaining jobs, teaches nothing.
  m.forget(7);
  m.observe(6, -1.0);
  EXPECT_NEAR(*m.remaining_busy_s(), 2 * 0.003 + 2 * 0.003, 1e-15);
  EXPECT_THROW(JobCostModel(shape(0, 1, 1)), std::invalid_argument);
}

}  // namespace
}  // namespace cafarm
