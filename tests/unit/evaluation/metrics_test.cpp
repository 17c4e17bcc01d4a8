// Unit tests of the outcome counts and the metric formulas (§4.2.2, §4.3.2).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <random>
#include <utility>

#include <nlohmann/json.hpp>

#include "evaluation/digest.hpp"
#include "evaluation/metrics.hpp"

namespace cafarm {
namespace {

JobResult result(Outcome o, int conflicts = 1, bool coc = true, double ava = 1.0, double err = 0.0) {
  JobResult r;
  r.outcome = o;
  r.alert = o == Outcome::cd || o == Outcome::fa || o == Outcome::in || o == Outcome::la;
  r.nmac = o == Outcome::md || o == Outcome::in || o == Outcome::la;
  r.nmac_unequipped = o == Outcome::cd || o == Outcome::md || o == Outcome::la;
  r.conflicts = r.alert ? conflicts : 0;
  r.clear_of_conflict = coc;
  r.feedback_availability = ava;
  r.feedback_error = err;
  return r;
}

TEST(Wilson, KnownValues) {
  // 34 of 3800 (Table 4.5, cooperative NMAC): hand-computed Wilson bounds.
  const Proportion p = wilson(34, 3800);
  EXPECT_NEAR(p.value, 0.0089474, 1e-6);
  EXPECT_NEAR(p.lo, 0.0064100, 1e-6);
  EXPECT_NEAR(p.hi, 0.0124766, 1e-6);
  const Proportion zero = wilson(0, 10);
  EXPECT_EQ(zero.lo, 0.0);
  EXPECT_NEAR(zero.hi, 0.27753, 1e-4);
  const Proportion none = wilson(0, 0);
  EXPECT_EQ(none.value, 0.0);
}

// The edges: every event (k = n) and more events than trials (k > n: the risk
// ratio above 1 when induced NMACs count in NM but not in NA, eq. 4.2.1).
TEST(Wilson, AllAndMoreThanAll) {
  constexpr double z = 1.959963984540054;
  for (std::uint64_t n : {1u, 10u, 3800u}) {
    const Proportion all = wilson(n, n);
    EXPECT_EQ(all.value, 1.0) << n;
    // 1 up to the last bit (the centre plus the half width rounds to 0.9999999999999999 for
    // some n; the store's wilson view computes the same double, schema_v2.sql).
    EXPECT_LE(all.hi, 1.0) << n;
    EXPECT_NEAR(all.hi, 1.0, 1e-15) << n;
    // The closed form of the lower bound at p = 1: n / (n + z^2).
    EXPECT_NEAR(all.lo, static_cast<double>(n) / (static_cast<double>(n) + z * z), 1e-12) << n;
  }
  EXPECT_NEAR(wilson(10, 10).lo, 0.722467, 1e-6);  // hand-computed
  // Above 1 the interval has no value (the square root's argument is negative for every
  // k > n): the bounds clamp to [0, 1], as the store's wilson view does (schema_v2.sql);
  // the value is the ratio itself.
  for (auto [k, n] : {std::pair<std::uint64_t, std::uint64_t>{2, 1}, {11, 10}, {3801, 3800}, {7600, 3800}}) {
    const Proportion above = wilson(k, n);
    EXPECT_EQ(above.value, static_cast<double>(k) / static_cast<double>(n)) << k << "/" << n;
    EXPECT_EQ(above.lo, 0.0) << k << "/" << n;
    EXPECT_EQ(above.hi, 1.0) << k << "/" << n;
    EXPECT_EQ(above.n, n);
  }
}

TEST(Metrics, FormulasOnHandMadeCounts) {
  // Table 4.5 cooperative counts: CR 1508, CD 1585, FA 673, MD 0, IN 4, LA 30.
  OutcomeCounts c;
  c.n = 3800;
  c.cr = 1508;
  c.cd = 1585;
  c.fa = 673;
  c.md = 0;
  c.in = 4;
  c.la = 30;
  EXPECT_EQ(c.nmac(), 34u);
  EXPECT_EQ(c.alerts(), 2292u);
  EXPECT_EQ(c.necessary_alerts(), 1615u);
  const Metrics m = compute_metrics(c);
  EXPECT_NEAR(m.rr.value, 0.0211, 5e-5);      // thesis RR 0.0211
  EXPECT_NEAR(m.pr_nmac.value, 0.0089, 5e-5); // thesis 0.0089
  EXPECT_NEAR(m.pr_ua.value, 0.2954, 5e-5);   // thesis 0.2954
}

TEST(Metrics, FeaturesCountOnlyAlertedEncounters) {
  OutcomeCounts c;
  c.add(result(Outcome::cr, 0, true, 0.0, 0.0));
  c.add(result(Outcome::cd, 1, true, 1.0, 0.2));
  c.add(result(Outcome::fa, 2, false, 0.5, 0.4));
  c.add(result(Outcome::la, 3, true, 0.0, 0.6));
  c.add(result(Outcome::md));
  EXPECT_EQ(c.n, 5u);
  EXPECT_EQ(c.alerts(), 3u);
  EXPECT_EQ(c.secondary_conflicts, 2u);
  EXPECT_EQ(c.clear_of_conflict, 2u);
  const Metrics m = compute_metrics(c);
  EXPECT_NEAR(m.pr_sc.value, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(m.pr_coc.value, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(m.e_ava, 0.5, 1e-12);
  EXPECT_NEAR(m.e_err, 0.4, 1e-12);
  EXPECT_NEAR(m.rr.value, 2.0 / 3.0, 1e-12);  // NM = MD + LA = 2, NA = CD + MD + LA = 3
  const nlohmann::json row = metrics_row(c);
  EXPECT_EQ(row["nmac"], 2);
  EXPECT_EQ(row["alerts"], 3);
  EXPECT_EQ(row["rr_ci95"].size(), 2u);
}

TEST(Digest, DependsOnValuesAndOrderOnly) {
  auto digest_of = [](const std::vector<JobResult>& rs) {
    ResultsDigest d(DigestLabels{});
    for (std::size_t i = 0; i < rs.size(); ++i) d.add(i, rs[i]);
    return d.hex();
  };
  std::vector<JobResult> a{result(Outcome::cr), result(Outcome::cd)};
  EXPECT_EQ(digest_of(a), digest_of(a));
  EXPECT_EQ(digest_of(a).size(), 64u);
  std::vector<JobResult> b = a;
  b[1].min_horizontal_m = 1e-300;
  EXPECT_NE(digest_of(a), digest_of(b));
  std::vector<JobResult> swapped{a[1], a[0]};
  EXPECT_NE(digest_of(a), digest_of(swapped));
  // The canonical text reads back to the same result.
  JobResult r = result(Outcome::la);
  r.min_vertical_m = 0.1 + 0.2;
  EXPECT_EQ(nlohmann::json::parse(canonical_result(r)).get<JobResult>(), r);
}

// Issue 26, item 7: the digest covers what labels the results (the version
// 2 text): two logics' names swapped, a condition renamed, a parameter, the
// seed or the step changed each give another digest; where a plug-in's file
// is installed does not.
TEST(Digest, CoversTheNamesAndResolvedParametersOfEveryLabel) {
  DigestLabels labels;
  labels.seed = 1;
  labels.encounter_count = 2;
  labels.step_s = 0.1;
  labels.conditions = {{"cooperative-0", false, false, 0.0, false, false, nlohmann::json::object()},
                       {"noisy-1", false, true, 1.0, false, false, nlohmann::json::object()}};
  labels.logics = {DigestLabels::logic("none", "none", nlohmann::json::object()),
                   DigestLabels::logic("CAS-30-500", "baseline", {{"detection.time_threshold_s", 30.0}})};
  const std::vector<JobResult> results{result(Outcome::cr), result(Outcome::cd), result(Outcome::fa),
                                       result(Outcome::md), result(Outcome::cr), result(Outcome::la),
                                       result(Outcome::in), result(Outcome::cd)};
  auto digest_of = [&](const DigestLabels& l) {
    ResultsDigest d(l);
    for (std::size_t i = 0; i < results.size(); ++i) d.add(i, results[i]);
    return d.hex();
  };
  const std::string base = digest_of(labels);
  EXPECT_EQ(base, digest_of(labels));
  std::vector<std::pair<std::string, DigestLabels>> edits;
  DigestLabels swapped = labels;
  std::swap(swapped.logics[0].name, swapped.logics[1].name);
  edits.emplace_back("logic names swapped", swapped);
  DigestLabels renamed = labels;
  renamed.conditions[1].name = "noisy-2";
  edits.emplace_back("condition renamed", renamed);
  DigestLabels level = labels;
  level.conditions[1].noise_level = 2.0;
  edits.emplace_back("noise level", level);
  DigestLabels parameter = labels;
  parameter.logics[1].parameters["detection.time_threshold_s"] = 15.0;
  edits.emplace_back("logic parameter", parameter);
  DigestLabels seed = labels;
  seed.seed = 2;
  edits.emplace_back("seed", seed);
  DigestLabels step = labels;
  step.step_s = 0.05;
  edits.emplace_back("step", step);
  // A name cannot pass for another field: each label line is one JSON array.
  DigestLabels tabbed = labels;
  tabbed.logics[0].name = "none\tnone";
  edits.emplace_back("a tab in a name", tabbed);
  for (const auto& [what, edited] : edits) EXPECT_NE(digest_of(edited), base) << what;
  // A plug-in's path is left out, its SHA-256 and parameters are covered.
  const nlohmann::json here = {{"path", "/opt/a/p.so"}, {"sha256", "ab"}, {"parameters", {{"k", 1}}}};
  nlohmann::json there = here;
  there["path"] = "/srv/b/p.so";
  nlohmann::json other_build = here;
  other_build["sha256"] = "cd";
  DigestLabels a = labels, b = labels, c = labels;
  a.logics[0] = DigestLabels::logic("mine", "plugin", here);
  b.logics[0] = DigestLabels::logic("mine", "plugin", there);
  c.logics[0] = DigestLabels::logic("mine", "plugin", other_build);
  EXPECT_EQ(digest_of(a), digest_of(b));
  EXPECT_NE(digest_of(a), digest_of(c));
}

// canonical_result writes the text directly; it must be, byte for byte, the
// JSON dump of the result that every stored digest was computed over.
TEST(CanonicalResult, IsTheJsonDumpOfTheResult) {
  std::mt19937_64 g(20261215);
  const double special[] = {0.0, -0.0, 1.0, 5.0, -1.0, 0.1 + 0.2, 1e-300, 4.9e-324, 2.2250738585072014e-308,
                            1e15, 1e16, 123456789012345678.0, 1e21, 1e-5, 1e-4, 0.001, 1.7976931348623157e308,
                            std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                            -std::numeric_limits<double>::infinity(), 30.48, 152.4, 1852.0};
  std::uniform_int_distribution<int> pick(0, 3), index(0, std::size(special) - 1), outcome(0, 5);
  std::uniform_real_distribution<double> metres(0.0, 20000.0);
  auto number = [&] {
    switch (pick(g)) {
      case 0: return special[index(g)];
      case 1: return metres(g);
      case 2: {  // any bits
        const std::uint64_t bits = g();
        double v;
        std::memcpy(&v, &bits, sizeof v);
        return v;
      }
      default: return std::round(metres(g));
    }
  };
  for (int n = 0; n < 20000; ++n) {
    JobResult r;
    r.nmac_unequipped = g() & 1;
    r.nmac = g() & 1;
    r.alert = g() & 1;
    r.outcome = static_cast<Outcome>(outcome(g));
    r.min_horizontal_m = number();
    r.min_vertical_m = number();
    r.min_horizontal_unequipped_m = number();
    r.min_vertical_unequipped_m = number();
    r.conflicts = static_cast<int>(g() % 2000) - 1000;
    r.clear_of_conflict = g() & 1;
    r.feedback_availability = number();
    r.feedback_error = number();
    r.first_alert_s = number();
    r.first_alert_tcpa_s = number();
    r.first_alert_range_h_m = number();
    r.first_alert_range_v_m = number();
    r.host_turning = g() & 1;
    r.host_horizontally_accelerating = g() & 1;
    r.host_vertically_accelerating = g() & 1;
    r.intruder_turning = g() & 1;
    r.intruder_horizontally_accelerating = g() & 1;
    r.intruder_vertically_accelerating = g() & 1;
    ASSERT_EQ(canonical_result(r), nlohmann::json(r).dump()) << "result " << n;
  }
}

}  // namespace
}  // namespace cafarm

#include "evaluation/subsets.hpp"

namespace cafarm {
namespace {

TEST(Subsets, EqualSizedRandomPartitionThatDependsOnTheSeedOnly) {
  const std::vector<int> a = random_subsets(1, 3800);
  EXPECT_EQ(a, random_subsets(1, 3800));
  EXPECT_NE(a, random_subsets(2, 3800));
  int sizes[4] = {0, 0, 0, 0};
  for (int s : a) ++sizes[s];
  for (int size : sizes) EXPECT_EQ(size, 950);
  // Not the trivial split into consecutive blocks.
  int same_as_block = 0;
  for (int i = 0; i < 3800; ++i) same_as_block += a[static_cast<std::size_t>(i)] == i / 950;
  EXPECT_LT(same_as_block, 1400);
}

TEST(Subsets, SampleStandardDeviationOverTheSubsets) {
  std::vector<OutcomeCounts> parts(4);
  // Pr(NM) of 0.1, 0.2, 0.3, 0.4 in the four subsets of 10 encounters.
  for (int s = 0; s < 4; ++s) {
    parts[static_cast<std::size_t>(s)].n = 10;
    parts[static_cast<std::size_t>(s)].md = static_cast<std::uint64_t>(s + 1);
    parts[static_cast<std::size_t>(s)].cr = 10 - static_cast<std::uint64_t>(s + 1);
  }
  const SubsetSpread spread = subset_spread(parts);
  EXPECT_NEAR(spread.pr_nmac, std::sqrt(((0.15 * 0.15) * 2 + (0.05 * 0.05) * 2) / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(spread.rr, 0.0);  // every subset has RR = 1
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

TEST(Metrics, ResolutionNmacsAndEmergencyConditionedProbability) {
  OutcomeCounts c;
  auto alerted = [](bool nmac, double rv_ft, double rh_ft, double tcpa_s) {
    JobResult r;
    r.alert = true;
    r.nmac = nmac;
    r.nmac_unequipped = true;
    r.outcome = nmac ? Outcome::la : Outcome::cd;
    r.first_alert_range_v_m = rv_ft * 0.3048;
    r.first_alert_range_h_m = rh_ft * 0.3048;
    r.first_alert_tcpa_s = tcpa_s;
    return r;
  };
  c.add(alerted(true, 40, 700, 2));     // in every condition
  c.add(alerted(false, 40, 700, 2));    // in every condition
  c.add(alerted(false, 1000, 2050, 8)); // r_V<1300 & r_H<2100, t<9, t<15
  c.add(alerted(true, 3000, 9000, 20)); // in none
  JobResult missed;
  missed.nmac = missed.nmac_unequipped = true;
  missed.outcome = Outcome::md;
  c.add(missed);  // no alert: no detection geometry, never in E
  EXPECT_EQ(c.resolution_nmacs(), 2u);  // LA + IN = NM - MD
  const nlohmann::json row = metrics_row(c);
  EXPECT_EQ(row["nm_res"], 2);
  const auto& e = row["emergencies"];
  ASSERT_EQ(e.size(), kEmergencyConditions.size());
  EXPECT_EQ(e[0]["condition"], "r_V<50ft,r_H<750ft");
  EXPECT_EQ(e[0]["n"], 2);
  EXPECT_EQ(e[0]["nmac"], 1);
  EXPECT_DOUBLE_EQ(e[0]["pr_nm_given_e"].get<double>(), 0.5);
  EXPECT_EQ(e[3]["n"], 3);   // r_V<1300ft, r_H<2100ft
  EXPECT_EQ(e[4]["n"], 2);   // t_lin<3s
  EXPECT_EQ(e[6]["n"], 3);   // t_lin<9s
  EXPECT_EQ(e[7]["n"], 3);   // t_lin<15s
  EXPECT_NEAR(e[7]["pr_nm_given_e"].get<double>(), 1.0 / 3.0, 1e-12);
}

}  // namespace
}  // namespace cafarm
