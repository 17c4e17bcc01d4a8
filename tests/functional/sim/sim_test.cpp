// Functional tests of the closed loop (Figure 3.1) and of run_job: the models
// together, with fixed seeds.
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "logic/logic_factory.hpp"
#include "sim/encounter_run.hpp"
#include "sim/in_process.hpp"
#include "sweep/sweep.hpp"

namespace cafarm {
namespace {

// A straight nominal trajectory through `at_tca` at tca = 40 s (level unless climb_mps, positive up).
NominalTrajectory straight(const Vec3& at_tca, double track_rad, double speed_mps, double climb_mps = 0.0) {
  NominalTrajectory t;
  const Vec3 v = ned_velocity(speed_mps, track_rad, 0.0) + Vec3(0.0, 0.0, -climb_mps);
  for (int k = 0; k <= 500; ++k) {
    t.position_m.push_back(at_tca + v * (k * 0.1 - 40.0));
    t.velocity_mps.push_back(v);
  }
  return t;
}

Encounter hand_made(double intruder_track_rad, double hmd_m, double vmd_m) {
  Encounter e;
  const double altitude = 8000.0 * units::ft;
  e.host_nominal = straight(Vec3(0, 0, -altitude), 0.0, 100.0);
  const Vec3 miss(0.0, hmd_m, -vmd_m);  // hmd to the east, intruder above by vmd
  e.intruder_nominal = straight(Vec3(0, 0, -altitude) + miss, intruder_track_rad, 90.0);
  return e;
}

struct ClosedLoop {
  HostAircraft host{HostParams{}};
  IntruderModel intruder{IntruderParams{}};
  SurveillanceModel surveillance{SurveillanceParams::ideal()};

  RunSummary unequipped(const Encounter& e) { return run_encounter(e, {host, intruder, nullptr}, nullptr, {}, 0.1); }
  RunSummary equipped(const Encounter& e, const std::string& logic_name) {
    auto logic = make_logic(logic_name);
    RandomStream noise(1, 0, streams::surveillance);
    return run_encounter(e, {host, intruder, &surveillance}, logic.get(), {&noise, nullptr}, 0.1);
  }
};

TEST(ClosedLoop, HeadOnNmacIsResolvedByCas30_500InTheIdealCondition) {
  ClosedLoop loop;
  const Encounter e = hand_made(M_PI, 20.0, 10.0);
  const RunSummary before = loop.unequipped(e);
  ASSERT_TRUE(before.nmac) << "horizontal " << before.min_horizontal_m << " m";
  const RunSummary after = loop.equipped(e, "CAS-30-500");
  EXPECT_TRUE(after.alert);
  EXPECT_FALSE(after.nmac) << "horizontal " << after.min_horizontal_m << " m, vertical " << after.min_vertical_m;
  EXPECT_GT(after.first_alert_s, 0.0);
  EXPECT_LT(after.first_alert_s, 40.0);
  EXPECT_GE(after.conflicts, 1);
  EXPECT_DOUBLE_EQ(after.feedback_availability, 1.0);  // no FOR: always available
  EXPECT_DOUBLE_EQ(after.feedback_error, 0.0);         // ideal: the track is the truth
}

TEST(ClosedLoop, CrossingNmacIsResolvedByCas30_500InTheIdealCondition) {
  ClosedLoop loop;
  const Encounter e = hand_made(M_PI / 2.0, 30.0, 0.0);  // intruder from the west, flying east
  ASSERT_TRUE(loop.unequipped(e).nmac);
  const RunSummary after = loop.equipped(e, "CAS-30-500");
  EXPECT_TRUE(after.alert);
  EXPECT_FALSE(after.nmac) << "horizontal " << after.min_horizontal_m << " m, vertical " << after.min_vertical_m;
}

TEST(ClosedLoop, UnequippedHostFollowsTheNominalTrajectory) {
  ClosedLoop loop;
  // Outside the NMAC volume (500 ft = 152.4 m, 100 ft = 30.48 m) on both axes.
  const Encounter e = hand_made(M_PI, 200.0, 50.0);
  const RunSummary r = loop.unequipped(e);
  EXPECT_FALSE(r.alert);
  EXPECT_FALSE(r.nmac);
  // Both aircraft fly their nominals to 1 m, well inside the margins to the volume (47.6 m, 19.5 m).
  EXPECT_NEAR(r.min_horizontal_m, 200.0, 1.0);
  EXPECT_NEAR(r.min_vertical_m, 50.0, 1.0);
  // The same geometry inside the volume is an NMAC (margins 2.4 m and 10.5 m to its limits).
  const RunSummary inside = loop.unequipped(hand_made(M_PI, 150.0, 20.0));
  EXPECT_TRUE(inside.nmac) << inside.min_horizontal_m << " m, " << inside.min_vertical_m << " m";
  EXPECT_NEAR(inside.min_horizontal_m, 150.0, 1.0);
  EXPECT_NEAR(inside.min_vertical_m, 20.0, 1.0);
}

// The NMAC volume (§4.2.1): horizontal separation < 500 ft AND vertical < 100 ft,
// strictly, at the same instant. Formation flights (same track and speed) hold a
// fixed offset; the two aircraft track their nominals to well under the margins used.
TEST(NmacVolume, IsStrictOnBothLimitsAndNeedsThemAtTheSameInstant) {
  ClosedLoop loop;
  const double altitude = 8000.0 * units::ft;
  auto formation = [&](double east_ft, double above_ft) {
    Encounter e;
    e.host_nominal = straight(Vec3(0, 0, -altitude), 0.0, 100.0);
    e.intruder_nominal = straight(Vec3(0.0, east_ft * units::ft, -altitude - above_ft * units::ft), 0.0, 100.0);
    const RunSummary r = loop.unequipped(e);
    EXPECT_NEAR(r.min_horizontal_m, east_ft * units::ft, 0.01) << east_ft << " ft east";
    EXPECT_NEAR(r.min_vertical_m, above_ft * units::ft, 0.01) << above_ft << " ft above";
    return r.nmac;
  };
  EXPECT_TRUE(formation(499.5, 99.5));
  EXPECT_TRUE(formation(0.0, 99.5));
  EXPECT_TRUE(formation(499.5, 0.0));
  EXPECT_FALSE(formation(500.5, 0.0));   // the horizontal limit alone
  EXPECT_FALSE(formation(0.0, 100.5));   // the vertical limit alone (a limit of 101 ft would call it an NMAC)
  EXPECT_FALSE(formation(500.5, 99.5));
  EXPECT_FALSE(formation(499.5, 100.5));
  // Not at the same instant: the intruder crosses the host's track 200 ft above it
  // (horizontal separation 0 there) and descends through the host's altitude 10 s
  // later, 1.3 km away: each limit is passed, never both at once.
  Encounter crossing;
  crossing.host_nominal = straight(Vec3(0, 0, -altitude), 0.0, 100.0);
  const double descent_mps = 20.0 * units::ft;  // 200 ft in 10 s
  crossing.intruder_nominal =
      straight(Vec3(0.0, 0.0, -altitude - 200.0 * units::ft), M_PI / 2.0, 90.0, -descent_mps);
  const RunSummary r = loop.unequipped(crossing);
  EXPECT_LT(r.min_horizontal_m, 500.0 * units::ft);
  EXPECT_GT(r.min_vertical_m, 100.0 * units::ft);
  EXPECT_FALSE(r.nmac);
}

TEST(ClosedLoop, NoLogicNeverAlertsAndLeavesTheRunUnchanged) {
  ClosedLoop loop;
  const Encounter e = hand_made(M_PI, 20.0, 10.0);
  const RunSummary a = loop.unequipped(e);
  const RunSummary b = loop.equipped(e, "none");
  EXPECT_FALSE(b.alert);
  EXPECT_EQ(a.nmac, b.nmac);
  EXPECT_DOUBLE_EQ(a.min_horizontal_m, b.min_horizontal_m);
}

Sweep small_sweep(const std::string& logics, int count) {
  return parse_sweep("name = \"t\"\nlogics = [" + logics + "]\n[encounters]\ncount = " + std::to_string(count) +
                         "\nseed = 3\n[[conditions]]\nname = \"cooperative-1\"\nnoise_level = 1.0\n"
                         "[[conditions]]\nname = \"non-cooperative-1\"\nfield_of_regard = true\nnoise_level = 1.0\n",
                     "test");
}

TEST(InProcess, ResultsAreIdenticalForEveryThreadCount) {
  const Sweep sweep = small_sweep("\"none\", \"CAS-30-500\"", 24);
  InProcessOptions one, three;
  one.threads = 1;
  three.threads = 3;
  const auto a = run_sweep_in_process(sweep, one);
  const auto b = run_sweep_in_process(sweep, three);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].error, "");
    EXPECT_EQ(a[i].result, b[i].result) << "job " << i;
  }
  EXPECT_EQ(digest_outcomes(sweep, a), digest_outcomes(sweep, b));
}

TEST(InProcess, JobResultDependsOnlyOnItsSpec) {
  const Sweep sweep = small_sweep("\"CAS-30-500\"", 10);
  // Job 13 run alone equals job 13 run inside the whole sweep.
  InProcessOptions options;
  const auto all = run_sweep_in_process(sweep, options);
  EXPECT_EQ(run_job(sweep.job(13)), all[13].result);
  EXPECT_EQ(run_job(sweep.job(13)), run_job(sweep.job(13)));
}

TEST(InProcess, BadSpecIsRefusedNamingTheField) {
  JobSpec spec;
  spec.step_s = 0.3;
  try {
    run_job(spec);
    FAIL() << "accepted step_s = 0.3";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("step_s"), std::string::npos) << e.what();
  }
  JobSpec bad_logic;
  bad_logic.logic = "CAS-30";
  EXPECT_THROW(run_job(bad_logic), std::invalid_argument);
}

// The standard set's NMAC rate and manoeuvring rates against thesis Table 4.2,
// on a reduced set of 760 encounters (every one of the 38 sets, 20 each, since
// the index maps to set (index / 100) % 38 we take encounters 0..19 of each set).
TEST(StandardSet, ReducedSetMatchesTable4_2WithinBinomialBounds) {
  OutcomeCounts counts;
  int host_turning = 0, host_h = 0, host_v = 0, intr_turning = 0, intr_h = 0, intr_v = 0;
  int n = 0;
  for (int set = 0; set < 38; ++set)
    for (int i = 0; i < 20; ++i) {
      JobSpec spec;
      spec.campaign_seed = 1;
      spec.encounter_index = static_cast<std::uint64_t>(set * 100 + i);
      const JobResult r = run_job(spec);
      counts.add(r);
      host_turning += r.host_turning;
      host_h += r.host_horizontally_accelerating;
      host_v += r.host_vertically_accelerating;
      intr_turning += r.intruder_turning;
      intr_h += r.intruder_horizontally_accelerating;
      intr_v += r.intruder_vertically_accelerating;
      ++n;
    }
  // 99% binomial bounds around the thesis's rates (z = 2.576).
  auto within = [n](int k, double p, const char* what) {
    const double sd = std::sqrt(p * (1.0 - p) / n);
    EXPECT_NEAR(static_cast<double>(k) / n, p, 2.576 * sd) << what << ": " << k << " of " << n;
  };
  within(static_cast<int>(counts.nmac()), 1615.0 / 3800.0, "NMAC");
  within(intr_turning, 324.0 / 3800.0, "intruder turning");
  within(intr_h, 915.0 / 3800.0, "intruder horizontally accelerating");
  within(intr_v, 3119.0 / 3800.0, "intruder vertically accelerating");
  within(host_turning, 260.0 / 3800.0, "host turning");
  within(host_h, 1664.0 / 3800.0, "host horizontally accelerating");
  within(host_v, 2065.0 / 3800.0, "host vertically accelerating");
}

}  // namespace
}  // namespace cafarm
