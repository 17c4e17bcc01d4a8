// Shipped sweeps small enough for CI against their literal digests (issue 32,
// item 1): any change of a result, or of the digest's text, fails here. The
// values and the update procedure are in tests/pinned_digests.hpp; the same
// sweep through `cafarm simulate --sweep FILE --digest` or the farm (`cafarm
// digest`) gives the same value (the farm's e2e tests hold them equal).
// Time on 2 cores: the Table 4.5 slice under 1 s, tp40 about 5 s.
#include <gtest/gtest.h>

#include <string>

#include "pinned_digests.hpp"
#include "sim/in_process.hpp"
#include "sweep/sweep.hpp"

namespace cafarm {
namespace {

std::string digest_of(const Sweep& sweep) {
  InProcessOptions options;
  options.threads = 2;
  const std::vector<JobOutcome> outcomes = run_sweep_in_process(sweep, options);
  for (std::uint64_t job = 0; job < outcomes.size(); ++job) EXPECT_EQ(outcomes[job].error, "") << "job " << job;
  return digest_outcomes(sweep, outcomes);
}

void expect_pinned(const std::string& now, const pinned::PinnedDigest& pin) {
  EXPECT_EQ(now, pin.sha256) << pin.name << ": now: " << now << " (update procedure: tests/pinned_digests.hpp)";
}

TEST(PinnedSweepDigest, TheFirst400EncountersOfTable4_5) {
  Sweep sweep = load_sweep(std::string(CAFARM_SOURCE_DIR) + "/examples/thesis/table-4-5.toml");
  ASSERT_EQ(sweep.encounter_count, 3800u);
  sweep.encounter_count = 400;  // the first 400 encounters of each of its two conditions
  expect_pinned(digest_of(sweep), pinned::kTable45Slice);
}

TEST(PinnedSweepDigest, Tp40) {
  const Sweep sweep = parse_sweep(
      "name = \"tp40\"\nlogics = [\"CAS-30-500-TP\"]\n[encounters]\ncount = 40\nseed = 1\n"
      "[[conditions]]\nname = \"cooperative-3\"\nfield_of_regard = false\nnoise_level = 3.0\n",
      "tp40");
  expect_pinned(digest_of(sweep), pinned::kTp40);
}

}  // namespace
}  // namespace cafarm
