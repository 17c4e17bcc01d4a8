// Unit tests of sweep files: parsing, validation messages, job expansion.
#include <gtest/gtest.h>

#include <filesystem>

#include "sweep/sweep.hpp"
#include "unit/sweep/sweep_error.hpp"

namespace cafarm {
namespace {

const char* kValid = R"(
name = "t"
logics = ["none", "CAS-30-500"]
[encounters]
count = 10
seed = 7
[[conditions]]
name = "cooperative-1"
noise_level = 1.0
[[conditions]]
name = "non-cooperative-0"
field_of_regard = true
)";

TEST(Sweep, ParsesConditionsLogicsAndDefaults) {
  const Sweep s = parse_sweep(kValid, "test.toml");
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.encounter_count, 10u);
  EXPECT_EQ(s.seed, 7u);
  EXPECT_DOUBLE_EQ(s.step_s, 0.1);
  ASSERT_EQ(s.conditions.size(), 2u);
  EXPECT_TRUE(s.conditions[0].noise);  // noise follows noise_level > 0 unless given
  EXPECT_FALSE(s.conditions[0].field_of_regard);
  EXPECT_FALSE(s.conditions[1].noise);
  EXPECT_TRUE(s.conditions[1].field_of_regard);
  EXPECT_EQ(s.logic_names(), (std::vector<std::string>{"none", "CAS-30-500"}));
  EXPECT_EQ(s.job_count(), 40u);
}

TEST(Sweep, ExpandsConditionMajorThenLogicThenEncounter) {
  const Sweep s = parse_sweep(kValid, "test.toml");
  const JobSpec first = s.job(0);
  EXPECT_EQ(first.condition.name, "cooperative-1");
  EXPECT_EQ(first.logic, "none");
  EXPECT_EQ(first.encounter_index, 0u);
  EXPECT_EQ(first.campaign_seed, 7u);
  const JobSpec j = s.job(2 * 10 + 1 * 10 + 3);  // condition 1, logic 1, encounter 3
  EXPECT_EQ(j.condition.name, "non-cooperative-0");
  EXPECT_EQ(j.logic, "CAS-30-500");
  EXPECT_EQ(j.encounter_index, 3u);
  EXPECT_THROW(s.job(40), std::out_of_range);
}

TEST(Sweep, JsonRoundTrip) {
  const Sweep s = parse_sweep(kValid, "test.toml");
  const Sweep back = sweep_from_json(sweep_to_json(s));
  EXPECT_EQ(sweep_to_json(back), sweep_to_json(s));
  for (std::uint64_t j = 0; j < s.job_count(); ++j) EXPECT_EQ(back.job(j), s.job(j));
}

TEST(Sweep, RejectsUnknownKeysNamingThem) {
  std::string text = kValid;
  text.replace(text.find("seed = 7"), 8, "seed = 7\nsed = 3");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("test.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("encounters.sed"), std::string::npos) << e;
  EXPECT_NE(error_of(std::string(kValid) + "\nextra = 1\n").find("unknown key"), std::string::npos);
}

TEST(Sweep, RejectsMissingKeys) {
  std::string no_count = kValid;
  no_count.erase(no_count.find("count = 10"), 10);
  EXPECT_NE(error_of(no_count).find("missing key 'encounters.count'"), std::string::npos) << error_of(no_count);
  std::string no_logics = kValid;
  no_logics.erase(no_logics.find("logics = "), std::string("logics = [\"none\", \"CAS-30-500\"]").size());
  EXPECT_NE(error_of(no_logics).find("logics"), std::string::npos);
  EXPECT_NE(error_of("name = \"x\"\nlogics=[\"none\"]\n[encounters]\ncount=1\nseed=1\n").find("conditions"),
            std::string::npos);
}

TEST(Sweep, RejectsOutOfRangeValuesWithTheRange) {
  std::string zero = kValid;
  zero.replace(zero.find("count = 10"), 10, "count = 0");
  const std::string e = error_of(zero);
  EXPECT_NE(e.find("encounters.count"), std::string::npos) << e;
  EXPECT_NE(e.find("[1, 10000000]"), std::string::npos) << e;
  std::string negative_noise = kValid;
  negative_noise.replace(negative_noise.find("noise_level = 1.0"), 17, "noise_level = -1.0");
  const std::string n = error_of(negative_noise);
  EXPECT_NE(n.find("conditions[0].noise_level"), std::string::npos) << n;
  EXPECT_NE(n.find("[0, 100]"), std::string::npos) << n;
  std::string step = std::string(kValid) ;
  step.insert(step.find("[[conditions]]"), "[simulation]\nstep_s = 2.0\n");
  EXPECT_NE(error_of(step).find("simulation.step_s"), std::string::npos) << error_of(step);
}

TEST(Sweep, RejectsWrongTypesBadLogicsAndDuplicates) {
  std::string wrong = kValid;
  wrong.replace(wrong.find("seed = 7"), 8, "seed = \"seven\"");
  EXPECT_NE(error_of(wrong).find("encounters.seed' must be an integer"), std::string::npos) << error_of(wrong);
  std::string bad_logic = kValid;
  bad_logic.replace(bad_logic.find("CAS-30-500"), 10, "CAS-thirty");
  EXPECT_NE(error_of(bad_logic).find("logics[1]"), std::string::npos) << error_of(bad_logic);
  std::string dup = kValid;
  dup.replace(dup.find("non-cooperative-0"), 17, "cooperative-1");
  EXPECT_NE(error_of(dup).find("used twice"), std::string::npos) << error_of(dup);
  EXPECT_NE(error_of("name = ").find("not valid TOML"), std::string::npos);
}

TEST(Sweep, EveryShippedSweepLoads) {
  // examples/*.toml and examples/thesis/*.toml: a typo in a shipped file (a key,
  // a range, a logic name) is refused here rather than by a user's first run.
  int loaded = 0;
  for (const char* dir : {"/examples", "/examples/thesis"}) {
    for (const auto& entry : std::filesystem::directory_iterator(std::string(CAFARM_SOURCE_DIR) + dir)) {
      if (entry.path().extension() != ".toml") continue;
      EXPECT_NO_THROW({
        const Sweep s = load_sweep(entry.path().string());
        EXPECT_GT(s.job_count(), 0u) << entry.path();
      }) << entry.path();
      ++loaded;
    }
  }
  EXPECT_GE(loaded, 7);
}

TEST(Sweep, LoadReportsAMissingFile) {
  EXPECT_THROW(load_sweep("/nonexistent/sweep.toml"), SweepError);
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

// Issue 12, item 9: sweeps that cannot mean anything are refused, naming the key and the range.
TEST(Sweep, RefusesStepsRatesAndSizesThatCannotMeanAnything) {
  auto with_step = [](const std::string& step) {
    return std::string("name = \"t\"\nlogics = [\"CAS-30-500\"]\n[encounters]\ncount = 10\nseed = 1\n[simulation]\nstep_s = ") +
           step + "\n[[conditions]]\nname = \"c\"\n";
  };
  for (const char* bad : {"1e-7", "1e-300", "0.1000000000001", "0.03", "0.0005"}) {
    const std::string e = error_of(with_step(bad));
    EXPECT_NE(e.find("step_s"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find("0.1 s / k for an integer k in 1..100"), std::string::npos) << bad << ": " << e;
  }
  for (const char* good : {"0.1", "0.05", "0.02", "0.01", "0.001"}) EXPECT_EQ(error_of(with_step(good)), "") << good;

  const std::string slow = "name = \"t\"\nlogics = [\"CAS-30-500@0.0001Hz\"]\n[encounters]\ncount = 10\nseed = 1\n"
                           "[[conditions]]\nname = \"c\"\n";
  EXPECT_NE(error_of(slow).find("update_rate_hz = 0.0001: allowed [0.1, 1000] Hz"), std::string::npos) << error_of(slow);

  std::string huge = "name = \"t\"\nlogics = [\"none\", \"CAS-30-500\", \"CAS-15-500\", \"CAS-20-500\", \"CAS-25-500\", "
                     "\"CAS-30-600\"]\n[encounters]\ncount = 10000000\nseed = 1\n";
  for (int c = 0; c < 1; ++c) huge += "[[conditions]]\nname = \"c" + std::to_string(c) + "\"\n";
  EXPECT_NE(error_of(huge).find("60000000 jobs: allowed at most 50000000"), std::string::npos) << error_of(huge);
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

// Issue 13: a 50,000-component dotted table header crashed the TOML parser.
TEST(Sweep, RefusesHugeOrDeeplyNestedFilesBeforeParsing) {
  std::string dotted = "[a";
  for (int i = 0; i < 50000; ++i) dotted += ".b";
  dotted += "]\n";
  const std::string e = error_of(std::string(kValid) + dotted);
  EXPECT_NE(e.find("characters: allowed at most 4096"), std::string::npos) << e.substr(0, 200);
  std::string deep = "[a";
  for (int i = 0; i < 40; ++i) deep += ".b";
  deep += "]\n";
  EXPECT_NE(error_of(std::string(kValid) + deep).find("nests 41 keys or tables deep: allowed at most 32"),
            std::string::npos)
      << error_of(std::string(kValid) + deep);
  std::string nested = "x = ";
  for (int i = 0; i < 40; ++i) nested += "{a = ";
  nested += "1" + std::string(40, '}') + "\n";
  EXPECT_NE(error_of(nested + kValid).find("keys or tables deep"), std::string::npos);
  EXPECT_NE(error_of(std::string(2 << 20, '#')).find("bytes: a sweep file may have at most 1048576"), std::string::npos);
  // Numbers, strings and comments do not count.
  EXPECT_EQ(error_of(std::string(kValid) + "# a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q.r.s.t.u.v.w.x.y.z.a.b.c.d.e.f.g.h.i\n"), "");
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

// Issue 14, item 3: K/N parts of a campaign's encounters (CampaignPart).
TEST(CampaignPart, PartsAreDisjointCoverEveryEncounterAndDifferInSizeByAtMostOne) {
  for (std::uint64_t encounters = 1; encounters <= 60; ++encounters) {
    for (std::uint64_t count = 1; count <= encounters; ++count) {
      std::uint64_t next = 0, smallest = encounters, largest = 0;
      for (std::uint64_t index = 1; index <= count; ++index) {
        const CampaignPart part{index, count};
        ASSERT_EQ(part.first_encounter(encounters), next) << index << "/" << count << " of " << encounters;
        const std::uint64_t size = part.end_encounter(encounters) - next;
        ASSERT_GE(size, 1u);
        smallest = std::min(smallest, size);
        largest = std::max(largest, size);
        for (std::uint64_t e = 0; e < encounters; ++e)
          ASSERT_EQ(part.holds_encounter(e, encounters), e >= next && e < part.end_encounter(encounters));
        next = part.end_encounter(encounters);
      }
      ASSERT_EQ(next, encounters);
      ASSERT_LE(largest - smallest, 1u);
    }
  }
}

TEST(CampaignPart, JobCountIsThePartsEncountersTimesTheGroups) {
  Sweep sweep;
  sweep.encounter_count = 50;
  sweep.conditions.resize(2);
  sweep.logics.resize(3);
  std::uint64_t total = 0;
  for (std::uint64_t k = 1; k <= 3; ++k) total += CampaignPart{k, 3}.job_count(sweep);
  EXPECT_EQ(total, sweep.job_count());
  EXPECT_EQ((CampaignPart{1, 3}.job_count(sweep)), 16u * 6u);
}

TEST(CampaignPart, ParsesKOfNAndRefusesAnythingElseNamingTheFieldAndTheRange) {
  EXPECT_EQ(parse_campaign_part("2/3", 50, "--part"), (CampaignPart{2, 3}));
  EXPECT_EQ(parse_campaign_part("50/50", 50, "--part"), (CampaignPart{50, 50}));
  for (const char* bad : {"0/3", "4/3", "1/0", "1/51", "a/b", "3", "", "/3", "2/", "-1/3", "1/3/4", " 1/3", "1/3x",
                          "1234567890/1234567891"}) {
    try {
      parse_campaign_part(bad, 50, "--part");
      ADD_FAILURE() << bad << " accepted";
    } catch (const SweepError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("--part: '" + std::string(bad) + "'"), std::string::npos) << what;
      EXPECT_NE(what.find("1 <= K <= N <= 50"), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

// JobNumbering is the expansion's order, and Sweep::job follows it.
TEST(JobNumbering, IsConditionMajorThenLogicThenEncounterAndInvertible) {
  Sweep sweep;
  sweep.encounter_count = 7;
  const std::vector<std::string> names = {"c0", "c1", "c2"};
  sweep.conditions.resize(3);
  for (std::size_t c = 0; c < 3; ++c) sweep.conditions[c].name = names[c];
  sweep.logics = {SweepLogic{"none", "", {}}, SweepLogic{"CAS-30-500", "", {}}};
  const JobNumbering n = sweep.numbering();
  std::uint64_t job = 0;
  for (std::uint64_t c = 0; c < 3; ++c)
    for (std::uint64_t l = 0; l < 2; ++l)
      for (std::uint64_t e = 0; e < 7; ++e, ++job) {
        EXPECT_EQ(n.condition(job), c);
        EXPECT_EQ(n.logic(job), l);
        EXPECT_EQ(n.encounter(job), e);
        EXPECT_EQ(n.group(job), c * 2 + l);
        EXPECT_EQ(n.job(c * 2 + l, e), job);
        const JobSpec spec = sweep.job(job);
        EXPECT_EQ(spec.condition.name, names[c]);
        EXPECT_EQ(spec.logic, sweep.logics[l].name);
        EXPECT_EQ(spec.encounter_index, e);
      }
  EXPECT_EQ(job, sweep.job_count());
}

}  // namespace
}  // namespace cafarm
