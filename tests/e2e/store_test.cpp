// The campaign store in process: the SQL views against the C++ metrics, exactly
// one result per job with duplicates counted, the digest, read-only queries.
#include <unistd.h>

#include <sqlite3.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "evaluation/digest.hpp"
#include "evaluation/metrics.hpp"
#include "store.hpp"

namespace cafarm::store {
namespace {

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = "/tmp/cafarm-store-test-" + std::to_string(getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".db";
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix);
    sweep_.name = "store-test";
    sweep_.encounter_count = 50;
    sweep_.seed = 3;
    ConditionSpec a, b;
    a.name = "cooperative-0";
    b.name = "noisy-1";
    b.noise = true;
    b.noise_level = 1.0;
    sweep_.conditions = {a, b};
    sweep_.logics = {"none", "CAS-30-500"};
  }
  void TearDown() override {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix);
  }
  // A made-up but self-consistent result for job j.
  static JobResult fake_result(std::mt19937_64& g) {
    JobResult r;
    std::uniform_int_distribution<int> outcome(0, 5), conflicts(0, 3), coin(0, 1);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    r.outcome = static_cast<Outcome>(outcome(g));
    r.alert = r.outcome == Outcome::cd || r.outcome == Outcome::fa || r.outcome == Outcome::in || r.outcome == Outcome::la;
    r.nmac = r.outcome == Outcome::md || r.outcome == Outcome::in || r.outcome == Outcome::la;
    r.nmac_unequipped = r.outcome == Outcome::cd || r.outcome == Outcome::md || r.outcome == Outcome::la;
    r.conflicts = r.alert ? 1 + conflicts(g) : 0;
    r.clear_of_conflict = coin(g) == 1;
    r.feedback_availability = unit(g);
    r.feedback_error = unit(g) * 0.3;
    r.min_horizontal_m = 1000.0 * unit(g);
    r.min_vertical_m = 100.0 * unit(g);
    r.first_alert_s = r.alert ? 30.0 * unit(g) : -1.0;
    r.host_turning = coin(g) == 1;
    return r;
  }
  std::string path_;
  Sweep sweep_;
};

TEST_F(StoreTest, MetricsViewEqualsTheLibraryMetricsAndResultsAreRecordedOnce) {
  Store store(path_, Store::Mode::create);
  const std::int64_t id = store.create_campaign(sweep_, {});
  ASSERT_EQ(store.job_states(id).size(), 200u);
  std::mt19937_64 g(42);
  std::vector<OutcomeCounts> counts(4);
  WriteBatch batch;
  ResultsDigest expected_digest;
  for (std::uint64_t job = 0; job < sweep_.job_count(); ++job) {
    StoredResult r;
    r.job = job;
    r.worker_id = "w";
    r.elapsed_s = 0.01;
    if (job == 17) {
      r.ok = false;
      r.error = "planner failed: bad thing";
      expected_digest.add(job, "error: " + r.error);
    } else {
      r.ok = true;
      r.result = fake_result(g);
      r.canonical = canonical_result(r.result);
      counts[job / sweep_.encounter_count].add(r.result);
      expected_digest.add(job, r.result);
    }
    batch.results.push_back(r);
  }
  EXPECT_EQ(store.write(id, batch), 0u);
  // The same results again: nothing stored twice, all counted as duplicates.
  EXPECT_EQ(store.write(id, batch), sweep_.job_count());
  const Progress p = store.progress(id);
  EXPECT_EQ(p.done, 199u);
  EXPECT_EQ(p.failed, 1u);
  EXPECT_EQ(p.pending, 0u);
  EXPECT_EQ(p.duplicates, 200u);
  EXPECT_EQ(store.digest(id), expected_digest.hex());

  const auto rows = store.metrics(id);
  ASSERT_EQ(rows.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    nlohmann::json expected = metrics_row(counts[k]);
    nlohmann::json row = rows[k];
    EXPECT_EQ(row["condition"], sweep_.conditions[k / 2].name);
    EXPECT_EQ(row["logic"], sweep_.logics[k % 2]);
    for (const char* key : {"n", "cr", "cd", "fa", "md", "in", "la", "nmac", "alerts", "necessary_alerts",
                            "secondary_conflicts", "clear_of_conflict"})
      EXPECT_EQ(row[key].get<std::int64_t>(), expected[key].get<std::int64_t>()) << key << " row " << k;
    // Both sides give no number (NaN in C++, NULL in SQL) where the Wilson interval
    // is undefined: RR above 1 (induced NMACs count in NM but not in NA).
    auto same = [&](const nlohmann::json& sql, const nlohmann::json& cpp, const std::string& what) {
      if (cpp.is_null()) {
        EXPECT_TRUE(sql.is_null()) << what << " row " << k << ": " << sql;
      } else {
        ASSERT_FALSE(sql.is_null()) << what << " row " << k;
        EXPECT_NEAR(sql.get<double>(), cpp.get<double>(), 1e-12) << what << " row " << k;
      }
    };
    for (const std::string key : {"rr", "pr_nmac", "pr_ua", "pr_sc", "pr_coc"}) {
      same(row[key], expected[key], key);
      same(row[key + "_ci95_lo"], expected[key + "_ci95"][0], key + "_ci95_lo");
      same(row[key + "_ci95_hi"], expected[key + "_ci95"][1], key + "_ci95_hi");
    }
    EXPECT_NEAR(row["e_ava"].get<double>(), expected["e_ava"].get<double>(), 1e-12);
    EXPECT_NEAR(row["e_err"].get<double>(), expected["e_err"].get<double>(), 1e-12);
  }
}

TEST_F(StoreTest, AssignmentsResumeAndReadOnlyQueries) {
  {
    Store store(path_, Store::Mode::create);
    const std::int64_t id = store.create_campaign(sweep_, {});
    WriteBatch batch;
    batch.assignments = {{0, "a"}, {1, "a"}, {2, "b"}};
    store.write(id, batch);
    EXPECT_EQ(store.progress(id).leased, 3u);
    store.reset_leases(id);
    EXPECT_EQ(store.progress(id).leased, 0u);
    EXPECT_EQ(store.progress(id).pending, 200u);
  }
  Store ro(path_, Store::Mode::read_only);
  std::ostringstream csv;
  ro.query_csv("SELECT job, attempts FROM jobs WHERE job < 3 ORDER BY job", csv);
  EXPECT_EQ(csv.str(), "job,attempts\n0,1\n1,1\n2,1\n");
  std::ostringstream ignored;
  EXPECT_THROW(ro.query_csv("DELETE FROM jobs", ignored), StoreError);
  EXPECT_THROW(ro.query_csv("SELECT 1; SELECT 2", ignored), StoreError);
  EXPECT_THROW(Store(path_ + ".missing", Store::Mode::read_only), StoreError);
}

}  // namespace
}  // namespace cafarm::store

namespace cafarm::store {
namespace {

class StoreV2Test : public StoreTest {
 protected:
  // A campaign whose (cooperative-0, none) jobs all failed; random results elsewhere.
  std::int64_t fill(Store& store, std::vector<OutcomeCounts>& counts) {
    const std::int64_t id = store.create_campaign(sweep_, {});
    std::mt19937_64 g(7);
    counts.assign(4, OutcomeCounts{});
    WriteBatch batch;
    for (std::uint64_t job = 0; job < sweep_.job_count(); ++job) {
      StoredResult r;
      r.job = job;
      r.worker_id = "w";
      if (job < sweep_.encounter_count) {
        r.error = "every job of this group failed";
      } else {
        r.ok = true;
        r.result = fake_result(g);
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        r.result.first_alert_tcpa_s = r.result.alert ? 20.0 * unit(g) : 0.0;
        r.result.first_alert_range_h_m = r.result.alert ? 1000.0 * unit(g) : 0.0;
        r.result.first_alert_range_v_m = r.result.alert ? 500.0 * unit(g) : 0.0;
        r.canonical = canonical_result(r.result);
        counts[job / sweep_.encounter_count].add(r.result);
      }
      batch.results.push_back(r);
    }
    store.write(id, batch);
    return id;
  }
};

TEST_F(StoreV2Test, AGroupWithoutResultsHasNullMetricsAndTheNewColumnsAreThere) {
  Store store(path_, Store::Mode::create);
  std::vector<OutcomeCounts> counts;
  const std::int64_t id = fill(store, counts);
  const auto rows = store.metrics(id);
  ASSERT_EQ(rows.size(), 4u);
  const nlohmann::json& empty = rows[0];
  EXPECT_EQ(empty["n"], 0);
  for (const char* key : {"rr", "rr_ci95_lo", "pr_nmac", "pr_nmac_ci95_hi", "pr_ua", "pr_sc", "pr_coc", "e_ava", "e_err"})
    EXPECT_TRUE(empty[key].is_null()) << key << " = " << empty[key] << ": a metric of no result must be NULL";
  EXPECT_TRUE(metrics_row(counts[0])["rr"].is_null()) << "and so must the library's";
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(rows[k]["nm_res"], metrics_row(counts[k])["nm_res"]) << k;
    EXPECT_EQ(rows[k]["field_of_regard"], 0);
    EXPECT_EQ(rows[k]["noise"], k >= 2 ? 1 : 0);
    EXPECT_EQ(rows[k]["noise_level"].get<double>(), k >= 2 ? 1.0 : 0.0);
  }
  const std::string table = format_metric_table(rows);
  EXPECT_NE(table.find("NULL"), std::string::npos) << table;
}

TEST_F(StoreV2Test, EmergencyViewEqualsTheLibrarysTables6_4And6_5) {
  Store store(path_, Store::Mode::create);
  std::vector<OutcomeCounts> counts;
  const std::int64_t id = fill(store, counts);
  std::ostringstream csv;
  store.query_csv("SELECT emergency_id, n, nmac, pr_nm_given_e, pr_nm_given_e_ci95_lo, pr_nm_given_e_ci95_hi "
                  "FROM emergencies WHERE campaign_id = " + std::to_string(id),
                  csv);
  std::istringstream lines(csv.str());
  std::string line;
  std::getline(lines, line);  // header
  int checked = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    const nlohmann::json expected = metrics_row(counts[k])["emergencies"];
    for (std::size_t index = 0; index < expected.size(); ++index) {
      const nlohmann::json& e = expected[index];
      ASSERT_TRUE(std::getline(lines, line));
      std::vector<std::string> f;
      std::stringstream ss(line);
      std::string x;
      while (std::getline(ss, x, ',')) f.push_back(x);
      if (!line.empty() && line.back() == ',') f.emplace_back();
      ASSERT_GE(f.size(), 4u) << line;
      EXPECT_EQ(f[0], std::to_string(index)) << "emergency " << e["condition"];
      EXPECT_EQ(std::stoll(f[1]), e["n"].get<long long>()) << line;
      EXPECT_EQ(std::stoll(f[2]), e["nmac"].get<long long>()) << line;
      if (e["pr_nm_given_e"].is_null()) {
        EXPECT_EQ(f[3], "") << line;
      } else {
        EXPECT_NEAR(std::stod(f[3]), e["pr_nm_given_e"].get<double>(), 1e-12) << line;
        EXPECT_NEAR(std::stod(f[4]), e["pr_nm_given_e_ci95"][0].get<double>(), 1e-12) << line;
        EXPECT_NEAR(std::stod(f[5]), e["pr_nm_given_e_ci95"][1].get<double>(), 1e-12) << line;
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4 * 8);
  EXPECT_FALSE(std::getline(lines, line)) << "extra row: " << line;
}

// A store of schema version 1 (the tables of today with the version-1 views):
// read-only commands refuse it saying how to upgrade; opening it for writing
// (or `cafarm migrate`) upgrades it in place with its results and digest unchanged.
TEST_F(StoreV2Test, AVersion1StoreIsRefusedReadOnlyAndMigratedOnOpenForWriting) {
  std::vector<OutcomeCounts> counts;
  std::string digest_before;
  std::vector<nlohmann::json> metrics_before;
  {
    Store store(path_, Store::Mode::create);
    const std::int64_t id = fill(store, counts);
    digest_before = store.digest(id);
    metrics_before = store.metrics(id);
  }
  {
    // Back to version 1: drop what version 2 added, recreate the version-1 views.
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &h), SQLITE_OK);
    std::ifstream v1(std::string(CAFARM_SOURCE_DIR) + "/schema/schema_v1.sql");
    std::stringstream text;
    text << v1.rdbuf();
    const std::string sql = text.str();
    const std::string views = sql.substr(sql.find("CREATE VIEW outcome_counts"));
    const std::string downgrade = "DROP VIEW emergencies; DROP VIEW metrics; DROP VIEW wilson; DROP VIEW rates; "
                                  "DROP VIEW emergency_counts; DROP VIEW outcome_counts; DROP TABLE emergency_conditions; "
                                  "ALTER TABLE campaigns DROP COLUMN local_workers; ALTER TABLE campaigns DROP COLUMN cafarm_version; "
                                  "DROP TABLE coordinator_locks; " +
                                  views;
    char* error = nullptr;
    ASSERT_EQ(sqlite3_exec(h, downgrade.c_str(), nullptr, nullptr, &error), SQLITE_OK) << (error ? error : "");
    sqlite3_close(h);
  }
  try {
    Store read_only(path_, Store::Mode::read_only);
    FAIL() << "a version-1 store was opened read-only";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("cafarm migrate --db"), std::string::npos) << e.what();
  }
  Store upgraded(path_, Store::Mode::read_write);
  EXPECT_TRUE(upgraded.migrated());
  const std::int64_t id = *upgraded.latest_campaign();
  EXPECT_EQ(upgraded.digest(id), digest_before);
  EXPECT_EQ(upgraded.metrics(id), metrics_before);
  EXPECT_EQ(upgraded.campaign(id).cafarm_version, "");  // made before version 3: unknown, not made up
  Store again(path_, Store::Mode::read_write);
  EXPECT_FALSE(again.migrated());
}

// A store of schema version 2 (before campaigns.cafarm_version): refused
// read-only with the hint, upgraded on open for writing; a new campaign
// records the cafarm that made it.
TEST_F(StoreV2Test, AVersion2StoreGainsTheCafarmVersionColumn) {
  std::vector<OutcomeCounts> counts;
  std::string digest_before;
  {
    Store store(path_, Store::Mode::create);
    const std::int64_t id = fill(store, counts);
    digest_before = store.digest(id);
    EXPECT_EQ(store.campaign(id).cafarm_version.rfind(CAFARM_TEST_VERSION " (git ", 0), 0u)
        << store.campaign(id).cafarm_version;
  }
  {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &h), SQLITE_OK);
    char* error = nullptr;
    ASSERT_EQ(sqlite3_exec(h, "ALTER TABLE campaigns DROP COLUMN cafarm_version; PRAGMA user_version = 2;", nullptr,
                           nullptr, &error),
              SQLITE_OK)
        << (error ? error : "");
    sqlite3_close(h);
  }
  try {
    Store read_only(path_, Store::Mode::read_only);
    FAIL() << "a version-2 store was opened read-only";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cafarm migrate --db"), std::string::npos) << e.what();
  }
  Store upgraded(path_, Store::Mode::read_write);
  EXPECT_TRUE(upgraded.migrated());
  EXPECT_EQ(upgraded.digest(*upgraded.latest_campaign()), digest_before);
}

}  // namespace
}  // namespace cafarm::store

namespace cafarm::store {
namespace {

// Issue 12, item 7: two processes creating the same new store at once used to
// fail with "table campaigns already exists"; now the second adds its campaign.
TEST_F(StoreTest, TwoCreatorsOfOneNewStoreBothAddTheirCampaign) {
  for (int trial = 0; trial < 8; ++trial) {
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix);
    std::vector<std::thread> creators;
    std::atomic<int> created{0};
    std::vector<std::string> errors(2);
    for (int k = 0; k < 2; ++k) {
      creators.emplace_back([&, k] {
        try {
          Store s(path_, Store::Mode::create);
          s.create_campaign(sweep_, {});
          ++created;
        } catch (const std::exception& e) {
          errors[k] = e.what();
        }
      });
    }
    for (auto& t : creators) t.join();
    EXPECT_EQ(created.load(), 2) << "trial " << trial << ": " << errors[0] << " | " << errors[1];
    Store check(path_, Store::Mode::read_only);
    EXPECT_EQ(*check.latest_campaign(), 2) << "trial " << trial;
  }
}

}  // namespace
}  // namespace cafarm::store
