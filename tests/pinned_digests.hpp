#pragma once
// The literal digests the suite pins (issue 32, item 1), in one table so that a
// change meant to move them is one small edit here. Every other digest test
// compares two outputs of the current code, which a change of the digest's
// text (its line format, the canonical result, the parameter lines) or of the
// simulation passes unseen; these do not.
//
// When a change is MEANT to move a pinned digest (results, the digest's text,
// a version bump of it), run
//   build/bin/cafarm_unit_tests --gtest_filter='PinnedDigest*'
//   build/bin/cafarm_functional_tests --gtest_filter='PinnedSweepDigest*'
// Each failing test prints "now: <digest>" with the entry's name: copy the
// value here and say in the commit which change moved it and why (as for the
// golden suite's tests/data/golden/jobs.json, whose regeneration command is in
// tests/functional/sim/golden_test.cpp; a change of results moves both).
#include <openssl/evp.h>

#include <string>
#include <string_view>

#include "evaluation/digest.hpp"

namespace cafarm::pinned {

struct PinnedDigest {
  std::string_view name;    // what was digested (the test that computes it names it the same)
  std::string_view sha256;  // lower-case hexadecimal
};

// The digest's own text on a fixed, hand-made input (tests/unit/evaluation/pinned_digest_test.cpp):
// moves with the line format, the canonical result text or the parameter lines, never with the simulation.
inline constexpr PinnedDigest kFixedInput{"fixed input: seed 1, one condition, one logic with a parameter, three hand-made results, one error",
                                          "f3190e5b76befe4e7fa2efddb778a8fdc1f7116e296f0cb8549123ecf5443beb"};
// The same for the smallest input, hand-checkable:
//   printf '["cafarm results digest",2]\n["campaign",0,0,0.0]\n7\t{}\n' | sha256sum
inline constexpr PinnedDigest kDocumentedLines{"no labels, job 7 with the text {}",
                                               "b38bbf00467cdd2e2a54df1dc88345a5eefc593ea98f6b0916fd78a69c742700"};
// Shipped sweeps small enough for CI (tests/functional/sim/pinned_digest_test.cpp): move with the
// simulation as well. They are the bits of the default build (deploy/build.sh: GCC, Release);
// deploy/sanitize.sh's clang build leaves them out. `cafarm simulate --sweep F --digest` printed the
// same values (F: the shipped file with `count = 400`; the test's tp40 sweep written to a file).
inline constexpr PinnedDigest kTable45Slice{
    "examples/thesis/table-4-5.toml, its first 400 encounters (CAS-30-500, cooperative-1 and non-cooperative-1)",
    "ead058119e175224afd324d5225d126f9a499daa537cc013ac5eaa37a28f6a4e"};
inline constexpr PinnedDigest kTp40{
    "tp40: 40 encounters of seed 1, CAS-30-500-TP, noise level 3, no FOR (the planner's profiling sweep, "
    "docs/deliberative.md)",
    "6ecede876553cf975dca17f06b028a3527ab41248612788c3734ea0e406bd5d4"};

// The planner inputs of Chapter 5's case collection (PinnedSweepDigest.PlannerCasesOf190Encounters,
// tests/functional/sim/planner_cases_test.cpp):
// SHA-256 of planner::case_set_to_json(first_alert_cases(...)) for 190 encounters of seed 1,
// CAS-30-500, non-cooperative-1.
inline constexpr PinnedDigest kPlannerCases190{
    "first-alert planner cases of 190 encounters (seed 1, CAS-30-500, non-cooperative-1), their JSON",
    "545443e7f5faa1b00220f098dcd53de90db4c331e4a33a79a148fbb6901c98d0"};

// Stores written by the real older builds (tests/data/stores/v<N>/, README.md there names the
// commit), upgraded by this build (StoreTest.StoresWrittenByOlderBuildsAreUpgradedWithTheirDigestAndViews,
// tests/e2e/store_test.cpp): the digest the old build printed (digest.txt beside the store) until
// a change of the digest's text moves it; then this value, not the file, is updated. Digest
// version 2 (issue 26, item 7: the labels covered) moved them all from the old builds'
// cd1c4911...; the value is the in-process `cafarm simulate --sweep tests/data/stores/v<N>/sweep.toml --digest`.
struct OlderStore {
  int version;  // its schema version
  PinnedDigest digest;
};
inline constexpr OlderStore kOlderStores[] = {
    {1, {"tests/data/stores/v1/campaign.db (cafarm 6a36b8a, 48 jobs), upgraded",
         "f848b228d7ac7a5648c35c4cec5b851dd5fc0af4875fe9bc6655ef42ef1193f3"}},
    {2, {"tests/data/stores/v2/campaign.db (cafarm 8435c57, 48 jobs), upgraded",
         "f848b228d7ac7a5648c35c4cec5b851dd5fc0af4875fe9bc6655ef42ef1193f3"}},
    {3, {"tests/data/stores/v3/campaign.db (cafarm c839b09, 48 jobs), upgraded",
         "f848b228d7ac7a5648c35c4cec5b851dd5fc0af4875fe9bc6655ef42ef1193f3"}},
    {4, {"tests/data/stores/v4/campaign.db (cafarm 5c46165, 48 jobs), upgraded",
         "f848b228d7ac7a5648c35c4cec5b851dd5fc0af4875fe9bc6655ef42ef1193f3"}},
    {5, {"tests/data/stores/v5/campaign.db (cafarm 5488a9e, 48 jobs), upgraded",
         "f848b228d7ac7a5648c35c4cec5b851dd5fc0af4875fe9bc6655ef42ef1193f3"}},
    {6, {"tests/data/stores/v6/campaign.db (cafarm 8ddd987, 48 jobs), upgraded",
         "f848b228d7ac7a5648c35c4cec5b851dd5fc0af4875fe9bc6655ef42ef1193f3"}},
    {7, {"tests/data/stores/v7/campaign.db (cafarm e444701, 48 jobs), upgraded",
         "f848b228d7ac7a5648c35c4cec5b851dd5fc0af4875fe9bc6655ef42ef1193f3"}},
    {8, {"tests/data/stores/v8/campaign.db (cafarm c74d878, 48 jobs), upgraded",
         "f848b228d7ac7a5648c35c4cec5b851dd5fc0af4875fe9bc6655ef42ef1193f3"}},
};
// What the older stores' metrics.csv holds, as the old build's `cafarm query` printed it.
inline constexpr const char* kOlderStoreMetricsQuery = "SELECT * FROM metrics";

// SHA-256 of a text, lower-case hexadecimal (for pins of texts other than results).
inline std::string sha256_of(std::string_view text) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(text.data(), text.size(), md, &length, EVP_sha256(), nullptr);
  return hex_text(md, length);
}

}  // namespace cafarm::pinned
