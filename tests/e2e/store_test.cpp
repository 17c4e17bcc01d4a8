// The campaign store in process: the SQL views against the C++ metrics, exactly
// one result per job with duplicates counted, the digest, read-only queries.
#include <unistd.h>

#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <regex>
#include <sstream>
#include <thread>
#include <tuple>

#include <gtest/gtest.h>

#include "evaluation/digest.hpp"
#include "evaluation/metrics.hpp"
#include "logic/logic_factory.hpp"
#include "pinned_digests.hpp"
#include "store.hpp"
#include "sweep/sweep.hpp"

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
    sweep_.logics = {SweepLogic{"none", "", {}}, SweepLogic{"CAS-30-500", "", {}}};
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
  ResultsDigest expected_digest(sweep_.digest_labels());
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
    EXPECT_EQ(row["logic"], sweep_.logics[k % 2].name);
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

std::string schema_file(const std::string& name) {
  std::ifstream in(std::string(CAFARM_SOURCE_DIR) + "/schema/" + name);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Version 2's views outcome_counts and emergency_counts, which aggregate the
// results table on every query (versions 2 and 3).
std::string aggregating_views_of_version_2() {
  const std::string v2 = schema_file("schema_v2.sql");
  const std::size_t begin = v2.find("CREATE VIEW outcome_counts");
  return v2.substr(begin, v2.find("CREATE VIEW rates") - begin);
}

void exec_sql(const std::string& path, const std::string& sql) {
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &h), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(h, sql.c_str(), nullptr, nullptr, &error);
  const std::string message = error != nullptr ? error : "";
  sqlite3_free(error);
  sqlite3_close(h);
  ASSERT_EQ(rc, SQLITE_OK) << message;
}

// Takes a store back to an older schema version, as that cafarm left it:
// what each later upgrade added is removed, results and jobs stay.
// The placeholders version 8 stored where a run has no value (schema_v9.sql made them NULL).
const char* const kVersion8Placeholders =
    "UPDATE results SET clear_of_conflict = coalesce(clear_of_conflict, 1), "
    "feedback_availability = coalesce(feedback_availability, 0.0), feedback_error = coalesce(feedback_error, 0.0), "
    "first_alert_s = coalesce(first_alert_s, -1.0), first_alert_tcpa_s = coalesce(first_alert_tcpa_s, 0.0), "
    "first_alert_range_h_m = coalesce(first_alert_range_h_m, 0.0), "
    "first_alert_range_v_m = coalesce(first_alert_range_v_m, 0.0) WHERE error IS NULL AND alert = 0;"
    "PRAGMA user_version = 8;";

void downgrade(const std::string& path, int version) {
  if (version >= 8) {
    exec_sql(path, kVersion8Placeholders);
    return;
  }
  // Version 7 kept each result's canonical text beside its typed columns
  // (schema_v8.sql dropped it), and told a success by it.
  std::vector<std::pair<std::int64_t, std::uint64_t>> successes;
  {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &h), SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT campaign_id, job FROM results WHERE error IS NULL", -1, &st, nullptr),
              SQLITE_OK);
    while (sqlite3_step(st) == SQLITE_ROW)
      successes.emplace_back(sqlite3_column_int64(st, 0), static_cast<std::uint64_t>(sqlite3_column_int64(st, 1)));
    sqlite3_finalize(st);
    sqlite3_close(h);
  }
  std::string sql = std::string(kVersion8Placeholders) + "ALTER TABLE results ADD COLUMN canonical TEXT;";
  {
    const Store current(path, Store::Mode::read_only);
    for (const auto& [id, job] : successes)
      sql += "UPDATE results SET canonical = '" + canonical_result(current.stored_result(id, job)->result) +
             "' WHERE campaign_id = " + std::to_string(id) + " AND job = " + std::to_string(job) + ";";
  }
  sql += "PRAGMA writable_schema = ON; UPDATE sqlite_master SET sql = replace(sql, "
         "'CHECK ((error IS NULL) = (outcome IS NOT NULL))', 'CHECK ((error IS NULL) = (canonical IS NOT NULL))') "
         "WHERE type = 'table' AND name = 'results'; PRAGMA writable_schema = OFF; PRAGMA user_version = 7;";
  if (version <= 6)
    // Version 6 had no campaign parts (schema_v7.sql).
    sql += "ALTER TABLE campaigns DROP COLUMN part; ALTER TABLE campaigns DROP COLUMN parts; PRAGMA user_version = 6;";
  if (version <= 5) {
    // Version 5's CHECK constraints with IN lists (schema_v6.sql rewrote them), written back as
    // schema_v6.sql writes them forward; a new connection reads the tables' text again.
    sql += "PRAGMA writable_schema = ON;";
    for (const auto& [table, column, values] :
         {std::tuple{"jobs", "state", std::vector<std::string>{"pending", "leased", "done", "failed"}},
          std::tuple{"results", "outcome", std::vector<std::string>{"CR", "CD", "FA", "MD", "IN", "LA"}},
          std::tuple{"workers", "state", std::vector<std::string>{"idle", "busy", "stopping", "left", "lost"}}}) {
      std::string in_list, or_chain;
      for (const std::string& v : values) {
        in_list += (in_list.empty() ? "" : ", ") + std::string("''") + v + "''";
        or_chain += (or_chain.empty() ? "" : " OR ") + std::string(column) + " = ''" + v + "''";
      }
      sql += "UPDATE sqlite_master SET sql = replace(sql, 'CHECK (" + or_chain + ")', 'CHECK (" + column + " IN (" +
             in_list + "))') WHERE type = 'table' AND name = '" + table + "';";
    }
    sql += "PRAGMA writable_schema = OFF; PRAGMA user_version = 5;";
  }
  if (version <= 4)
    sql += "ALTER TABLE logics DROP COLUMN kind; ALTER TABLE logics DROP COLUMN parameters_json; "
           "ALTER TABLE conditions DROP COLUMN parameters_json; PRAGMA user_version = 4;";
  if (version <= 3)
    sql += "DROP VIEW outcome_counts; DROP VIEW emergency_counts; DROP VIEW result_totals_from_results; "
           "DROP VIEW emergency_totals_from_results; DROP TABLE result_totals; DROP TABLE emergency_totals; " +
           aggregating_views_of_version_2() + "PRAGMA user_version = 3;";
  if (version <= 2) sql += "ALTER TABLE campaigns DROP COLUMN cafarm_version; PRAGMA user_version = 2;";
  if (version <= 1) {
    const std::string v1 = schema_file("schema_v1.sql");
    sql += "DROP VIEW emergencies; DROP VIEW metrics; DROP VIEW wilson; DROP VIEW rates; DROP VIEW emergency_counts; "
           "DROP VIEW outcome_counts; DROP TABLE emergency_conditions; ALTER TABLE campaigns DROP COLUMN local_workers; "
           "DROP TABLE coordinator_locks; " +
           v1.substr(v1.find("CREATE VIEW outcome_counts"));  // ends with PRAGMA user_version = 1
  }
  exec_sql(path, sql);
}

// A read-only open of a store of an older version is refused, naming its
// version and the command that upgrades it.
void expect_refused_read_only(const std::string& path, int version) {
  try {
    Store read_only(path, Store::Mode::read_only);
    ADD_FAILURE() << "a version-" << version << " store was opened read-only";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version " + std::to_string(version)), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cafarm migrate --db"), std::string::npos) << e.what();
  }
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
  ASSERT_NO_FATAL_FAILURE(downgrade(path_, 1));
  expect_refused_read_only(path_, 1);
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
  ASSERT_NO_FATAL_FAILURE(downgrade(path_, 2));
  expect_refused_read_only(path_, 2);
  Store upgraded(path_, Store::Mode::read_write);
  EXPECT_TRUE(upgraded.migrated());
  const std::int64_t old_id = *upgraded.latest_campaign();
  EXPECT_EQ(upgraded.digest(old_id), digest_before);
  // The column's value after the upgrade: unknown for the campaign made before it (not made up) ...
  EXPECT_EQ(upgraded.campaign(old_id).cafarm_version, "");
  // ... and this cafarm's build for a campaign made after it.
  const std::int64_t new_id = upgraded.create_campaign(sweep_, {});
  EXPECT_EQ(upgraded.campaign(new_id).cafarm_version.rfind(CAFARM_TEST_VERSION " (git ", 0), 0u)
      << upgraded.campaign(new_id).cafarm_version;
}

}  // namespace
}  // namespace cafarm::store

namespace cafarm::store {
namespace {

// One cell of a query's answer: its SQLite type and its value, reals as stored.
struct Cell {
  int type = SQLITE_NULL;
  std::int64_t integer = 0;
  double real = 0.0;
  std::string text;
};
using Rows = std::vector<std::vector<Cell>>;

Rows rows_of(sqlite3* h, const std::string& sql) {
  sqlite3_stmt* s = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(h, sql.c_str(), -1, &s, nullptr), SQLITE_OK) << sqlite3_errmsg(h) << ": " << sql;
  Rows rows;
  while (s != nullptr && sqlite3_step(s) == SQLITE_ROW) {
    std::vector<Cell> row(static_cast<std::size_t>(sqlite3_column_count(s)));
    for (int c = 0; c < sqlite3_column_count(s); ++c) {
      Cell& cell = row[static_cast<std::size_t>(c)];
      cell.type = sqlite3_column_type(s, c);
      if (cell.type == SQLITE_INTEGER) cell.integer = sqlite3_column_int64(s, c);
      if (cell.type == SQLITE_FLOAT) cell.real = sqlite3_column_double(s, c);
      if (cell.type == SQLITE_TEXT) cell.text = reinterpret_cast<const char*>(sqlite3_column_text(s, c));
    }
    rows.push_back(std::move(row));
  }
  sqlite3_finalize(s);
  return rows;
}

// Row by row, cell by cell: the same types, integers, texts and NULLs; reals
// to `relative` (0: bit for bit).
void expect_same_rows(const Rows& got, const Rows& expected, double relative, const std::string& what) {
  ASSERT_EQ(got.size(), expected.size()) << what;
  for (std::size_t r = 0; r < got.size(); ++r) {
    ASSERT_EQ(got[r].size(), expected[r].size()) << what << " row " << r;
    for (std::size_t c = 0; c < got[r].size(); ++c) {
      const Cell& a = got[r][c];
      const Cell& b = expected[r][c];
      const std::string where = what + " row " + std::to_string(r) + " column " + std::to_string(c);
      ASSERT_EQ(a.type, b.type) << where << " (a NULL must stay NULL, an integer an integer)";
      EXPECT_EQ(a.integer, b.integer) << where;
      EXPECT_EQ(a.text, b.text) << where;
      if (relative == 0.0) {
        EXPECT_EQ(a.real, b.real) << where;
      } else {
        EXPECT_NEAR(a.real, b.real, relative * std::max(1.0, std::abs(b.real))) << where;
      }
    }
  }
}

// The views of versions 2 and 3 over the raw results, as TEMP views raw_*:
// outcome_counts and emergency_counts aggregate the results table, and
// rates, wilson, metrics and emergencies are built on those.
void create_raw_views(sqlite3* h) {
  const std::string v2 = schema_file("schema_v2.sql");
  std::string views = v2.substr(v2.find("CREATE VIEW outcome_counts"));
  views = views.substr(0, views.find("PRAGMA user_version"));
  views = std::regex_replace(views, std::regex(R"(\b(outcome_counts|emergency_counts|rates|wilson|metrics|emergencies)\b)"),
                             "raw_$1");
  views = std::regex_replace(views, std::regex("CREATE VIEW"), "CREATE TEMP VIEW");
  char* error = nullptr;
  ASSERT_EQ(sqlite3_exec(h, views.c_str(), nullptr, nullptr, &error), SQLITE_OK) << (error ? error : "");
}

class StoreV4Test : public StoreTest {
 protected:
  // A result of job `job` as a worker sends it: failed, or a random
  // self-consistent one with its first-alert geometry (emergencies) and run time.
  static StoredResult result_of(std::uint64_t job, bool failed, std::mt19937_64& g) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    StoredResult r;
    r.job = job;
    r.worker_id = job % 2 == 0 ? "w-even" : "w-odd";
    r.elapsed_s = 0.001 + 0.1 * unit(g);
    if (failed) {
      r.error = "planner failed";
      return r;
    }
    r.ok = true;
    r.result = fake_result(g);
    r.result.first_alert_tcpa_s = r.result.alert ? 20.0 * unit(g) : 0.0;
    r.result.first_alert_range_h_m = r.result.alert ? 1000.0 * unit(g) : 0.0;
    r.result.first_alert_range_v_m = r.result.alert ? 500.0 * unit(g) : 0.0;
    return r;
  }
  // Writes the results of `jobs` in batches of `batch_size`, in the order given.
  static void write_results(Store& store, std::int64_t id, const std::vector<std::uint64_t>& jobs,
                            std::size_t batch_size, const std::function<bool(std::uint64_t)>& failed,
                            std::mt19937_64& g) {
    for (std::size_t begin = 0; begin < jobs.size(); begin += batch_size) {
      WriteBatch batch;
      for (std::size_t k = begin; k < std::min(jobs.size(), begin + batch_size); ++k)
        batch.results.push_back(result_of(jobs[k], failed(jobs[k]), g));
      store.write(id, batch);
    }
  }
  // Every row of each metric view, in the store and over the raw results (raw_*).
  void expect_views_equal_the_raw_aggregation(double relative) {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    create_raw_views(h);
    for (const std::string view : {"outcome_counts", "emergency_counts", "metrics", "emergencies"}) {
      const Rows stored = rows_of(h, "SELECT * FROM " + view);
      EXPECT_FALSE(stored.empty()) << view;
      expect_same_rows(stored, rows_of(h, "SELECT * FROM raw_" + view), relative, view);
    }
    sqlite3_close(h);
  }
};

// (a) Two campaigns; results out of job order in several batches with
// duplicates; a group whose jobs all failed and failures elsewhere; a group
// of campaign 2 with no result at all; failed results retried and then
// stored: every view equals the aggregation of the raw results.
TEST_F(StoreV4Test, TheTotalsGiveEveryViewAsTheRawResultsDo) {
  Store store(path_, Store::Mode::create);
  const std::int64_t first = store.create_campaign(sweep_, {});
  Sweep other = sweep_;
  other.name = "other";
  other.encounter_count = 40;
  other.conditions.push_back(ConditionSpec{});
  other.conditions.back().name = "third";
  const std::int64_t second = store.create_campaign(other, {});
  std::mt19937_64 g(11);
  std::vector<std::uint64_t> jobs(sweep_.job_count());
  std::iota(jobs.begin(), jobs.end(), 0);
  std::shuffle(jobs.begin(), jobs.end(), g);
  auto first_failed = [&](std::uint64_t job) { return job < sweep_.encounter_count || job % 13 == 5; };
  write_results(store, first, jobs, 37, first_failed, g);
  // The same jobs again (a worker's duplicates): ignored, the totals unchanged.
  write_results(store, first, std::vector<std::uint64_t>(jobs.begin(), jobs.begin() + 60), 60,
                [](std::uint64_t) { return false; }, g);
  // Campaign 2: every group but the last (third, CAS-30-500) gets results.
  std::vector<std::uint64_t> some(other.job_count() - other.encounter_count);
  std::iota(some.begin(), some.end(), 0);
  std::shuffle(some.begin(), some.end(), g);
  write_results(store, second, some, 50, [](std::uint64_t job) { return job % 7 == 0; }, g);
  expect_views_equal_the_raw_aggregation(1e-12);

  // resume --retry-failed takes the failed results out of the totals; half of them then succeed.
  const std::uint64_t retried = store.retry_failed(first);
  ASSERT_GT(retried, sweep_.encounter_count);
  std::vector<std::uint64_t> again;
  for (std::uint64_t job = 0; job < sweep_.job_count(); ++job)
    if (first_failed(job) && job % 2 == 0) again.push_back(job);
  write_results(store, first, again, 16, [](std::uint64_t) { return false; }, g);
  expect_views_equal_the_raw_aggregation(1e-12);

  for (const std::int64_t id : {first, second}) {
    EXPECT_TRUE(store.inconsistencies(id).empty()) << store.inconsistencies(id).front();
    std::ostringstream mean;
    store.query_csv("SELECT avg(elapsed_s) FROM results WHERE campaign_id = " + std::to_string(id), mean);
    EXPECT_NEAR(store.progress(id).mean_elapsed_s, std::stod(mean.str().substr(mean.str().find('\n') + 1)), 1e-12);
  }
}

// (b) A version-3 store (views aggregating the results) is refused read-only
// and upgraded on open for writing: its totals are filled from the results
// and every view gives the same rows, bit for bit, and the same digest.
TEST_F(StoreV4Test, AVersion3StoreIsUpgradedWithTheSameViewsAndDigest) {
  std::string digest_before;
  std::int64_t id = 0;
  {
    Store store(path_, Store::Mode::create);
    id = store.create_campaign(sweep_, {});
    std::mt19937_64 g(5);
    std::vector<std::uint64_t> jobs(sweep_.job_count());
    std::iota(jobs.begin(), jobs.end(), 0);
    std::shuffle(jobs.begin(), jobs.end(), g);
    jobs.resize(jobs.size() - 30);  // an unfinished campaign
    write_results(store, id, jobs, 64, [&](std::uint64_t job) { return job < sweep_.encounter_count || job % 11 == 3; },
                  g);
    digest_before = store.digest(id);
  }
  ASSERT_NO_FATAL_FAILURE(downgrade(path_, 3));
  std::map<std::string, Rows> version_3;
  {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    for (const std::string view : {"outcome_counts", "emergency_counts", "metrics", "emergencies"})
      version_3[view] = rows_of(h, "SELECT * FROM " + view);
    sqlite3_close(h);
  }
  expect_refused_read_only(path_, 3);
  {
    Store upgraded(path_, Store::Mode::read_write);
    EXPECT_TRUE(upgraded.migrated());
    EXPECT_EQ(upgraded.digest(id), digest_before);
    EXPECT_TRUE(upgraded.inconsistencies(id).empty()) << upgraded.inconsistencies(id).front();
  }
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  for (const auto& [view, rows] : version_3) expect_same_rows(rows_of(h, "SELECT * FROM " + view), rows, 0.0, view);
  sqlite3_close(h);
  // The upgraded store goes on counting: the missing results, then the views against the raw ones.
  Store store(path_, Store::Mode::read_write);
  EXPECT_FALSE(store.migrated());
  std::vector<std::uint64_t> missing;
  const std::vector<JobState> states = store.job_states(id);
  for (std::uint64_t job = 0; job < states.size(); ++job)
    if (states[job] == JobState::pending) missing.push_back(job);
  ASSERT_EQ(missing.size(), 30u);
  std::mt19937_64 g(6);
  write_results(store, id, missing, 8, [](std::uint64_t) { return false; }, g);
  expect_views_equal_the_raw_aggregation(1e-12);
}

// (c) A result taken away outside cafarm (its job set pending again, so that
// no other check notices and a resume would store it a second time) leaves
// the totals stale: inconsistencies names the group, so digest and report refuse.
TEST_F(StoreV4Test, TotalsThatDisagreeWithTheResultsAreReported) {
  std::int64_t id = 0;
  {
    Store store(path_, Store::Mode::create);
    id = store.create_campaign(sweep_, {});
    std::vector<std::uint64_t> jobs(sweep_.job_count());
    std::iota(jobs.begin(), jobs.end(), 0);
    std::mt19937_64 g(9);
    write_results(store, id, jobs, 100, [](std::uint64_t) { return false; }, g);
    EXPECT_TRUE(store.inconsistencies(id).empty());
  }
  // Job 120: condition noisy-1 (jobs 100..199), logic none (100..149).
  ASSERT_NO_FATAL_FAILURE(exec_sql(path_, "DELETE FROM results WHERE job = 120; UPDATE jobs SET state = 'pending' WHERE job = 120"));
  {
    const Store store(path_, Store::Mode::read_only);
    const auto found = store.inconsistencies(id);
    ASSERT_EQ(found.size(), 1u) << found.front();
    EXPECT_EQ(found[0],
              "1 (condition, logic) group(s) whose totals (result_totals, emergency_totals) disagree with their results "
              "(first: noisy-1 / none)");
  }
  // The totals edited directly are found the same way.
  ASSERT_NO_FATAL_FAILURE(exec_sql(path_, "UPDATE emergency_totals SET n = n + 1 WHERE condition_id = 0 AND logic_id = 1 "
                                          "AND emergency_id = 7"));
  const Store store(path_, Store::Mode::read_only);
  const auto found = store.inconsistencies(id);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NE(found[0].find("2 (condition, logic) group(s)"), std::string::npos) << found[0];
  EXPECT_NE(found[0].find("(first: cooperative-0 / CAS-30-500)"), std::string::npos) << found[0];
}

// Issue 26, item 7, the tamper model of docs/farm.md: the digest covers the
// labels (swapping two logics' names in the logics table, with the stored
// sweep or without, changes it, as renaming a condition does), an edit of
// the labels on one side only is named by inconsistencies() (so `digest` and
// `report` refuse), and a value edited with its totals fixed up (here one no
// total covers) changes the digest while nothing flags it.
TEST_F(StoreV4Test, TheDigestCoversTheLabelsAndALabelEditedOnOneSideIsNamed) {
  std::int64_t id = 0;
  std::string original;
  {
    Store store(path_, Store::Mode::create);
    id = store.create_campaign(sweep_, {});
    std::vector<std::uint64_t> jobs(sweep_.job_count());
    std::iota(jobs.begin(), jobs.end(), 0);
    std::mt19937_64 g(26);
    write_results(store, id, jobs, 100, [](std::uint64_t) { return false; }, g);
    ASSERT_TRUE(store.inconsistencies(id).empty());
    original = store.digest(id);
    // The rows give the labels the sweep gives in process (simulate --digest).
    EXPECT_EQ(ResultsDigest(store.digest_labels(id)).hex(), ResultsDigest(sweep_.digest_labels()).hex());
  }
  auto state = [&] {
    const Store store(path_, Store::Mode::read_only);
    return std::pair{store.digest(id), store.inconsistencies(id)};
  };
  auto store_sweep = [&](const Sweep& sweep) {
    std::string json = sweep_to_json(sweep);
    std::string quoted;
    for (char ch : json) quoted += ch == '\'' ? std::string("''") : std::string(1, ch);
    exec_sql(path_, "UPDATE campaigns SET sweep_json = '" + quoted + "' WHERE campaign_id = " + std::to_string(id));
  };
  // The logics table's names swapped (UNIQUE names: through a third one).
  ASSERT_NO_FATAL_FAILURE(exec_sql(path_, "UPDATE logics SET name = 'x' WHERE logic_id = 0; "
                                          "UPDATE logics SET name = 'none' WHERE logic_id = 1; "
                                          "UPDATE logics SET name = 'CAS-30-500' WHERE logic_id = 0"));
  {
    const auto [digest, found] = state();
    EXPECT_NE(digest, original);
    ASSERT_EQ(found.size(), 2u);
    EXPECT_EQ(found[0], "logic 0 is 'CAS-30-500' in the logics table and 'none' in the stored sweep");
    EXPECT_EQ(found[1], "logic 1 is 'none' in the logics table and 'CAS-30-500' in the stored sweep");
  }
  // ... and in the stored sweep too: consistent, and another digest.
  Sweep swapped = sweep_;
  std::swap(swapped.logics[0], swapped.logics[1]);
  ASSERT_NO_FATAL_FAILURE(store_sweep(swapped));
  {
    const auto [digest, found] = state();
    EXPECT_TRUE(found.empty()) << found.front();
    EXPECT_NE(digest, original);
  }
  // Back as it was: the digest is the original again.
  ASSERT_NO_FATAL_FAILURE(exec_sql(path_, "UPDATE logics SET name = 'x' WHERE logic_id = 0; "
                                          "UPDATE logics SET name = 'CAS-30-500' WHERE logic_id = 1; "
                                          "UPDATE logics SET name = 'none' WHERE logic_id = 0"));
  ASSERT_NO_FATAL_FAILURE(store_sweep(sweep_));
  EXPECT_EQ(state().first, original);
  // A condition renamed in the stored sweep alone, then in its row too.
  Sweep renamed = sweep_;
  renamed.conditions[1].name = "noisy-2";
  ASSERT_NO_FATAL_FAILURE(store_sweep(renamed));
  {
    const auto [digest, found] = state();
    EXPECT_EQ(digest, original);  // the rows are what the digest reads, and they say noisy-1 ...
    ASSERT_EQ(found.size(), 1u);  // ... so the stored sweep's other name is named
    EXPECT_EQ(found[0], "condition 1 is 'noisy-1' in the conditions table and 'noisy-2' in the stored sweep");
  }
  ASSERT_NO_FATAL_FAILURE(exec_sql(path_, "UPDATE conditions SET name = 'noisy-2' WHERE condition_id = 1"));
  {
    const auto [digest, found] = state();
    EXPECT_TRUE(found.empty()) << found.front();
    EXPECT_NE(digest, original);
  }
  ASSERT_NO_FATAL_FAILURE(exec_sql(path_, "UPDATE conditions SET name = 'noisy-1' WHERE condition_id = 1"));
  ASSERT_NO_FATAL_FAILURE(store_sweep(sweep_));
  EXPECT_EQ(state().first, original);
  // A separation no total covers, edited: consistent, but not the same digest.
  ASSERT_NO_FATAL_FAILURE(exec_sql(path_, "UPDATE results SET min_horizontal_m = min_horizontal_m + 1 WHERE job = 7"));
  {
    const auto [digest, found] = state();
    EXPECT_TRUE(found.empty()) << found.front();
    EXPECT_NE(digest, original);
  }
}

}  // namespace
}  // namespace cafarm::store

namespace cafarm::store {
namespace {

// Schema version 5 (issue 11): the logics and conditions rows keep what the
// jobs ran with, resolved; a version-4 store gains the same rows on upgrade.
TEST_F(StoreV4Test, LogicsAndConditionsKeepTheirResolvedParameters) {
  const Sweep sweep = parse_sweep(
      "name = \"v5\"\nlogics = [\"CAS-30-500\", {name = \"TP-H300\", kind = \"deliberative\", "
      "planner.separation_vertical_ft = 300}, \"none\"]\n[encounters]\ncount = 4\nseed = 2\n"
      "[[conditions]]\nname = \"cooperative-0\"\n[[conditions]]\nname = \"wide\"\nnoise_level = 1\n"
      "surveillance.sigma_north_ft = 100\n",
      "v5.toml");
  const std::string logics_sql = "SELECT name, kind, parameters_json FROM logics ORDER BY logic_id";
  const std::string conditions_sql = "SELECT name, parameters_json FROM conditions ORDER BY condition_id";
  std::int64_t id = 0;
  std::string digest_before;
  Rows logics, conditions;
  {
    Store store(path_, Store::Mode::create);
    id = store.create_campaign(sweep, {});
    digest_before = store.digest(id);
  }
  {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    logics = rows_of(h, logics_sql);
    conditions = rows_of(h, conditions_sql);
    sqlite3_close(h);
  }
  ASSERT_EQ(logics.size(), 3u);
  // A shorthand resolved by its name, a table as the job specs carry it, "none" with no parameters.
  EXPECT_EQ(logics[0][1].text, "baseline");
  EXPECT_EQ(nlohmann::json::parse(logics[0][2].text), resolve_logic_name("CAS-30-500").at("parameters"));
  EXPECT_EQ(logics[1][1].text, "deliberative");
  EXPECT_EQ(nlohmann::json::parse(logics[1][2].text), sweep.job(sweep.encounter_count).logic_parameters);
  EXPECT_NEAR(nlohmann::json::parse(logics[1][2].text).at("planner.separation_vertical_m").get<double>(), 300 * 0.3048, 1e-9);
  EXPECT_EQ(logics[2][1].text, "none");
  ASSERT_EQ(conditions.size(), 2u);
  const nlohmann::json wide = nlohmann::json::parse(conditions[1][1].text);
  EXPECT_EQ(wide, sweep.conditions[1].resolved_parameters());
  EXPECT_NEAR(wide.at("surveillance").at("sigma_north_m").get<double>(), 100 * 0.3048, 1e-9);
  EXPECT_NE(nlohmann::json::parse(conditions[0][1].text), wide);
  // Back to version 4 (the columns gone), then upgraded: the same rows, the same digest.
  ASSERT_NO_FATAL_FAILURE(downgrade(path_, 4));
  expect_refused_read_only(path_, 4);
  {
    Store upgraded(path_, Store::Mode::read_write);
    EXPECT_TRUE(upgraded.migrated());
    EXPECT_EQ(upgraded.digest(id), digest_before);
  }
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  expect_same_rows(rows_of(h, logics_sql), logics, 0.0, "logics");
  expect_same_rows(rows_of(h, conditions_sql), conditions, 0.0, "conditions");
  sqlite3_close(h);
}

// Schema version 6 (issue 14, item 3): the CHECK constraints without IN
// lists, which SQLite checked by building a temporary b-tree per statement.
// They refuse and admit the same values; a version-5 store is upgraded to them
// with its digest unchanged, and the coordinator's statements build no
// temporary b-tree any more.
TEST_F(StoreV4Test, ChecksWithoutInListsAdmitWhatTheyAdmittedBefore) {
  std::mt19937_64 g(6);
  std::int64_t id = 0;
  std::string digest_before;
  {
    Store store(path_, Store::Mode::create);
    id = store.create_campaign(sweep_, {});
    std::vector<std::uint64_t> jobs(sweep_.job_count());
    std::iota(jobs.begin(), jobs.end(), 0);
    write_results(store, id, jobs, 7, [](std::uint64_t j) { return j % 5 == 0; }, g);
    digest_before = store.digest(id);
  }
  const std::string checks_sql =
      "SELECT name, instr(sql, ' IN (''') > 0 FROM sqlite_master WHERE type = 'table' AND "
      "name IN ('jobs', 'results', 'workers') ORDER BY name";
  auto expect_checks = [&](bool with_in_lists, const char* when) {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    const Rows rows = rows_of(h, checks_sql);
    sqlite3_close(h);
    ASSERT_EQ(rows.size(), 3u) << when;
    for (const auto& row : rows) EXPECT_EQ(row[1].integer, with_in_lists ? 1 : 0) << row[0].text << " " << when;
  };
  expect_checks(false, "new store");
  ASSERT_NO_FATAL_FAILURE(downgrade(path_, 5));
  expect_checks(true, "after going back to version 5");
  expect_refused_read_only(path_, 5);
  {
    Store upgraded(path_, Store::Mode::read_write);
    EXPECT_TRUE(upgraded.migrated());
    EXPECT_EQ(upgraded.digest(id), digest_before);
    EXPECT_TRUE(upgraded.inconsistencies(id).empty());
  }
  expect_checks(false, "upgraded");
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &h), SQLITE_OK);
  auto run = [&](const std::string& sql) {
    char* error = nullptr;
    const int rc = sqlite3_exec(h, sql.c_str(), nullptr, nullptr, &error);
    const std::string message = error != nullptr ? error : "";
    sqlite3_free(error);
    return std::pair{rc, message};
  };
  ASSERT_EQ(run("INSERT INTO workers (worker_id, state, first_seen, last_seen) VALUES ('w', 'idle', 0, 0)").first,
            SQLITE_OK);
  // Refused as before, each value that was refused.
  for (const std::string& bad :
       {std::string("UPDATE jobs SET state = 'bogus' WHERE job = 1"), std::string("UPDATE jobs SET state = 'Done' WHERE job = 1"),
        std::string("UPDATE results SET outcome = 'XX' WHERE job = 1"), std::string("UPDATE workers SET state = 'gone'")}) {
    const auto [rc, message] = run(bad);
    EXPECT_EQ(rc, SQLITE_CONSTRAINT) << bad << ": " << message;
    EXPECT_NE(message.find("CHECK constraint failed"), std::string::npos) << bad << ": " << message;
  }
  // Admitted as before: every allowed value, and no outcome (a failed job).
  for (const char* state : {"pending", "leased", "done", "failed"})
    EXPECT_EQ(run(std::string("UPDATE jobs SET state = '") + state + "' WHERE job = 1").first, SQLITE_OK) << state;
  for (const char* outcome : {"CR", "CD", "FA", "MD", "IN", "LA"})
    EXPECT_EQ(run(std::string("UPDATE results SET outcome = '") + outcome + "' WHERE job = 1").first, SQLITE_OK) << outcome;
  EXPECT_EQ(run("UPDATE results SET outcome = NULL WHERE job = 0").first, SQLITE_OK);
  for (const char* state : {"idle", "busy", "stopping", "left", "lost"})
    EXPECT_EQ(run(std::string("UPDATE workers SET state = '") + state + "'").first, SQLITE_OK) << state;
  // What the rewrite is for: the coordinator's statements build no temporary b-tree.
  for (const std::string& statement :
       {std::string("UPDATE jobs SET state = ?, worker_id = ? WHERE campaign_id = ? AND job = ?"),
        std::string("INSERT OR IGNORE INTO results (campaign_id, job, worker_id, elapsed_s, finished_at, error, "
                    "outcome) VALUES (?, ?, ?, ?, ?, ?, ?)")}) {
    const Rows program = rows_of(h, "EXPLAIN " + statement);
    for (const auto& op : program) EXPECT_NE(op[1].text, "OpenEphemeral") << statement;
  }
  sqlite3_close(h);
}

// Issue 14, item 3: with its checkpoints on another thread the store's
// commits do not copy the WAL, yet the WAL stays bounded (a commit past the
// bound waits for the checkpoint, so the next transaction starts the WAL
// afresh), and the store ends exactly as with SQLite's own checkpoints.
TEST_F(StoreV4Test, BackgroundCheckpointsKeepTheWalBoundedAndTheStoreTheSame) {
  Sweep big = sweep_;
  big.encounter_count = 5000;  // 20,000 jobs, about 4 MB of results and their job rows
  std::vector<std::uint64_t> jobs(big.job_count());
  std::iota(jobs.begin(), jobs.end(), 0);
  const auto failed = [](std::uint64_t j) { return j % 97 == 0; };
  const std::string plain_path = path_ + ".plain.db";
  std::string digest_plain;
  {
    Store plain(plain_path, Store::Mode::create);
    const std::int64_t id = plain.create_campaign(big, {});
    std::mt19937_64 g(14);
    write_results(plain, id, jobs, 400, failed, g);
    digest_plain = plain.digest(id);
  }
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(plain_path + suffix);
  constexpr std::int64_t kMaxWalBytes = 1024 * 1024;
  std::uintmax_t largest_wal = 0;
  std::int64_t id = 0;
  {
    Store store(path_, Store::Mode::create);
    id = store.create_campaign(big, {});
    std::mt19937_64 g(14);
    {
      BackgroundCheckpoints checkpoints(store, kMaxWalBytes);
      for (std::size_t begin = 0; begin < jobs.size(); begin += 400) {
        WriteBatch batch;
        for (std::size_t k = begin; k < std::min(jobs.size(), begin + 400); ++k)
          batch.results.push_back(result_of(jobs[k], failed(jobs[k]), g));
        store.write(id, batch);
        largest_wal = std::max(largest_wal, std::filesystem::file_size(path_ + "-wal"));
      }
      EXPECT_EQ(checkpoints.error(), "");
    }
    EXPECT_EQ(store.digest(id), digest_plain);
    EXPECT_TRUE(store.inconsistencies(id).empty());
  }
  // Bounded: the bytes past which a commit waits, plus the largest transaction
  // (400 results: under 400 kB of pages, each with its frame header).
  EXPECT_LT(largest_wal, static_cast<std::uintmax_t>(kMaxWalBytes + 1024 * 1024));
  EXPECT_GT(std::filesystem::file_size(path_), 3u * kMaxWalBytes) << "the results were copied into the database";
  Store read_only(path_, Store::Mode::read_only);
  EXPECT_EQ(read_only.digest(id), digest_plain);
}

// A new store has 16 KiB pages (kPageSizeBytes: the coordinator writes about
// 15 % less per result than with SQLite's 4 KiB); the page size stays with the file.
TEST_F(StoreTest, ANewStoreHasTheLargerPagesAndKeepsThem) {
  auto page_size = [&] {
    sqlite3* h = nullptr;
    EXPECT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(h, "PRAGMA page_size", -1, &s, nullptr);
    sqlite3_step(s);
    const int size = sqlite3_column_int(s, 0);
    sqlite3_finalize(s);
    sqlite3_close(h);
    return size;
  };
  {
    Store store(path_, Store::Mode::create);
    store.create_campaign(sweep_, {});
  }
  EXPECT_EQ(page_size(), kPageSizeBytes);
  {
    Store again(path_, Store::Mode::read_write);
    again.create_campaign(sweep_, {});
  }
  EXPECT_EQ(page_size(), kPageSizeBytes);
}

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


// Issue 14, item 3: a campaign bigger than one coordinator runs as parts
// (CampaignPart), each a campaign of its own store, which merge_parts joins.
class StorePartsTest : public StoreTest {
 protected:
  std::string part_path(const std::string& name) const { return path_ + "." + name; }
  void TearDown() override {
    StoreTest::TearDown();
    for (const std::string& name : made_)
      for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(part_path(name) + suffix);
  }
  // Job `job`'s result: the same whichever store records it.
  static StoredResult result_of(std::uint64_t job) {
    std::mt19937_64 g(1000 + job);
    StoredResult r;
    r.job = job;
    r.worker_id = "w" + std::to_string(job % 3);
    r.elapsed_s = 0.001 * static_cast<double>(job % 7);
    if (job % 41 == 5) {
      r.error = "deliberate failure of job " + std::to_string(job);
    } else {
      r.ok = true;
      r.result = fake_result(g);
    }
    return r;
  }
  // Records every job the campaign holds (each handed out once first), the workers seen, some duplicates.
  static void record_all(Store& store, std::int64_t id, std::uint64_t duplicates = 0) {
    const std::vector<JobState> states = store.job_states(id);
    WriteBatch batch;
    for (std::uint64_t job = 0; job < states.size(); ++job) {
      if (states[job] == JobState::outside) continue;
      batch.assignments.push_back({job, result_of(job).worker_id});
      batch.results.push_back(result_of(job));
    }
    // w0..w2 ran the jobs; "bystander" (say, a worker of another campaign in
    // the same file) ran none of them.
    for (int w = 0; w < 4; ++w) {
      WorkerRow row;
      row.worker_id = w < 3 ? "w" + std::to_string(w) : "bystander";
      row.host = "h";
      row.state = "left";
      row.jobs_done = static_cast<std::uint64_t>(id * 10 + w);
      batch.workers.push_back(row);
    }
    batch.duplicates = duplicates;
    store.write(id, batch);
    store.mark_finished(id);
  }
  // The digest of the sweep recorded as one whole campaign (in path_).
  std::string whole_campaign_digest() {
    Store whole(path_, Store::Mode::create);
    const std::int64_t id = whole.create_campaign(sweep_, {});
    record_all(whole, id);
    return whole.digest(id);
  }
  // A store holding part `part` of `sweep`, recorded completely.
  std::string part_store(const std::string& name, const Sweep& sweep, CampaignPart part, bool record = true) {
    made_.push_back(name);
    Store store(part_path(name), Store::Mode::create);
    const std::int64_t id = store.create_campaign(sweep, {}, std::nullopt, part);
    if (record) record_all(store, id, part.index);
    return part_path(name);
  }
  std::vector<std::string> made_;
};

TEST_F(StorePartsTest, PartsHoldTheirEncountersOfEveryGroupAndMergeIntoTheWholeCampaign) {
  std::string whole_digest;
  std::vector<nlohmann::json> whole_metrics;
  {
    Store whole(path_, Store::Mode::create);
    const std::int64_t id = whole.create_campaign(sweep_, {});
    record_all(whole, id);
    whole_digest = whole.digest(id);
    whole_metrics = whole.metrics(id);
  }
  // 50 encounters in 3 parts: 0..15, 16..32, 33..49 of each of the 4 groups.
  std::vector<std::string> parts;
  for (std::uint64_t k = 1; k <= 3; ++k) {
    const CampaignPart part{k, 3};
    parts.push_back(part_store("part" + std::to_string(k), sweep_, part));
    Store store(parts.back(), Store::Mode::read_only);
    const CampaignInfo c = store.campaign(1);
    ASSERT_TRUE(c.part.has_value());
    EXPECT_EQ(*c.part, part);
    const std::uint64_t first = std::vector<std::uint64_t>{0, 16, 33}[k - 1];
    const std::uint64_t end = std::vector<std::uint64_t>{16, 33, 50}[k - 1];
    EXPECT_EQ(c.jobs_held(), 4 * (end - first));
    const std::vector<JobState> states = store.job_states(1);
    ASSERT_EQ(states.size(), 200u);
    for (std::uint64_t job = 0; job < states.size(); ++job) {
      const std::uint64_t e = job % 50;
      EXPECT_EQ(states[job] == JobState::outside, e < first || e >= end) << "job " << job << " part " << k;
    }
    EXPECT_EQ(store.progress(1).total, c.jobs_held());
    EXPECT_TRUE(store.inconsistencies(1).empty());
  }
  // Merged in any order of the files: the whole campaign's results, digest and metrics.
  for (const auto& order : {std::vector<std::size_t>{0, 1, 2}, std::vector<std::size_t>{2, 0, 1}}) {
    const std::string merged_path = part_path("merged" + std::to_string(order[0]));
    made_.push_back("merged" + std::to_string(order[0]));
    std::vector<std::string> inputs;
    for (std::size_t i : order) inputs.push_back(parts[i]);
    Store merged(merged_path, Store::Mode::create);
    const MergeSummary m = merged.merge_parts(inputs, {});
    EXPECT_EQ(m.parts_count, 3u);
    EXPECT_TRUE(m.missing.empty());
    EXPECT_EQ(m.merged.size(), 3u);
    EXPECT_EQ(m.jobs, 200u);
    EXPECT_EQ(m.recorded, 200u);
    const CampaignInfo c = merged.campaign(m.campaign_id);
    EXPECT_FALSE(c.part.has_value());
    EXPECT_TRUE(c.finished);
    EXPECT_EQ(c.duplicates, 1u + 2u + 3u);
    EXPECT_EQ(merged.digest(m.campaign_id), whole_digest);
    EXPECT_TRUE(merged.inconsistencies(m.campaign_id).empty());
    const std::vector<nlohmann::json> rows = merged.metrics(m.campaign_id);
    ASSERT_EQ(rows.size(), whole_metrics.size());
    for (std::size_t r = 0; r < rows.size(); ++r) {
      for (const auto& [key, value] : whole_metrics[r].items()) {
        if (value.is_number_float())
          EXPECT_NEAR(rows[r][key].get<double>(), value.get<double>(), 1e-12) << key;
        else
          EXPECT_EQ(rows[r][key], value) << key;
      }
    }
    // Each worker that ran a job of a part once, with the row of the part that
    // heard it last (the counts are its process's); not the bystander.
    const auto workers = merged.workers();
    EXPECT_EQ(workers.size(), 3u);
    for (const WorkerRow& w : workers) EXPECT_EQ(w.jobs_done % 10, static_cast<std::uint64_t>(w.worker_id[1] - '0'));
  }
}

TEST_F(StorePartsTest, AMissingPartLeavesItsJobsPendingForResumeAndTheRestEqualsTheWhole) {
  const std::string whole_digest = whole_campaign_digest();
  const std::string p1 = part_store("p1", sweep_, {1, 3});
  const std::string p3 = part_store("p3", sweep_, {3, 3});
  // Part 2 was started but its coordinator stopped: leased jobs, no results (not merged here).
  made_.push_back("merged");
  Store merged(part_path("merged"), Store::Mode::create);
  const MergeSummary m = merged.merge_parts({p3, p1}, {});
  EXPECT_EQ(m.missing, std::vector<std::uint64_t>{2});
  EXPECT_EQ(m.recorded, 200u - 4u * 17u);
  const CampaignInfo c = merged.campaign(m.campaign_id);
  EXPECT_FALSE(c.finished);
  EXPECT_TRUE(merged.inconsistencies(m.campaign_id).empty());
  const std::vector<JobState> states = merged.job_states(m.campaign_id);
  for (std::uint64_t job = 0; job < states.size(); ++job) {
    const bool in_part_2 = job % 50 >= 16 && job % 50 < 33;
    if (in_part_2)
      EXPECT_EQ(states[job], JobState::pending) << job;
    else
      EXPECT_TRUE(states[job] == JobState::done || states[job] == JobState::failed) << job;
  }
  // What resume does with them: the rest recorded, the whole campaign's digest.
  WriteBatch rest;
  for (std::uint64_t job = 0; job < states.size(); ++job)
    if (states[job] == JobState::pending) rest.results.push_back(result_of(job));
  merged.write(m.campaign_id, rest);
  EXPECT_EQ(merged.digest(m.campaign_id), whole_digest);
  EXPECT_TRUE(merged.inconsistencies(m.campaign_id).empty());
}

TEST_F(StorePartsTest, UnfinishedPartsMergeWithTheirLeasesPending) {
  made_.push_back("p1");
  {
    Store store(part_path("p1"), Store::Mode::create);
    const std::int64_t id = store.create_campaign(sweep_, {}, std::nullopt, CampaignPart{1, 2});
    WriteBatch batch;
    batch.assignments.push_back({0, "w0"});
    batch.assignments.push_back({1, "w0"});
    batch.results.push_back(result_of(0));
    store.write(id, batch);
  }
  const std::string p2 = part_store("p2", sweep_, {2, 2});
  Store merged(path_, Store::Mode::create);
  const MergeSummary m = merged.merge_parts({part_path("p1"), p2}, {});
  EXPECT_TRUE(m.missing.empty());
  EXPECT_EQ(m.recorded, 100u + 1u);
  const std::vector<JobState> states = merged.job_states(m.campaign_id);
  EXPECT_EQ(states[0], JobState::done);
  EXPECT_EQ(states[1], JobState::pending);  // its lease ended with its coordinator
  EXPECT_FALSE(merged.campaign(m.campaign_id).finished);
  EXPECT_TRUE(merged.inconsistencies(m.campaign_id).empty());
}

TEST_F(StorePartsTest, PartsThatAreNotOfOneSplitOfOneSweepAreRefusedAndTheStoreIsUnchanged) {
  const std::string p1 = part_store("p1", sweep_, {1, 2});
  const std::string p1_again = part_store("p1-again", sweep_, {1, 2});
  const std::string p2 = part_store("p2", sweep_, {2, 2});
  const std::string third = part_store("third", sweep_, {2, 3});
  Sweep other = sweep_;
  other.seed = 4;
  const std::string other_seed = part_store("other-seed", other, {2, 2});
  made_.push_back("whole");
  {
    Store whole(part_path("whole"), Store::Mode::create);
    whole.create_campaign(sweep_, {});
  }
  made_.push_back("live");
  {
    Store live(part_path("live"), Store::Mode::create);
    const std::int64_t id = live.create_campaign(sweep_, {}, std::nullopt, CampaignPart{2, 2});
    live.acquire_coordinator(id, local_host_name(), static_cast<std::int64_t>(getpid()));
  }
  Store out(path_, Store::Mode::create);
  const std::int64_t before = out.create_campaign(sweep_, {});
  auto refused = [&](const std::vector<std::string>& inputs, const std::string& expected) {
    try {
      out.merge_parts(inputs, {});
      ADD_FAILURE() << "merged; expected: " << expected;
    } catch (const StoreError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
    EXPECT_EQ(out.latest_campaign(), before) << expected;
  };
  refused({p1, p1_again}, "part 1/2 is in both");
  refused({p1, other_seed}, "(sweep_json) differs");
  refused({p1, third}, "(parts N)");
  refused({p1, part_path("whole")}, "holds no campaign part");
  refused({p1, part_path("live")}, "is being coordinated");
  refused({p1, path_}, "is the store merged into");
  refused({p1, part_path("absent")}, "no such store (give a file, or FILE:ID");
  refused({}, "no part store given");
  // A part store damaged by hand: a result without its job's state.
  {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(p2.c_str(), &h), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(h, "UPDATE jobs SET state = 'pending' WHERE job = 40", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(h);
  }
  refused({p1, p2}, "inconsistent");
}

// A file that holds a part twice (part 1/2 run again into the same file) is
// refused whole, with the hint; FILE:ID picks one campaign of it, and the
// merge is the whole campaign's. An ID that is not a part of the file is named.
TEST_F(StorePartsTest, FileColonIdPicksOneCampaignOfAFileThatHoldsAPartTwice) {
  const std::string whole_digest = whole_campaign_digest();
  const std::string doubled = part_store("doubled", sweep_, {1, 2});
  {
    Store again(doubled, Store::Mode::read_write);
    record_all(again, again.create_campaign(sweep_, {}, std::nullopt, CampaignPart{1, 2}));
  }
  const std::string p2 = part_store("p2", sweep_, {2, 2});
  made_.push_back("merged");
  Store out(part_path("merged"), Store::Mode::create);
  try {
    out.merge_parts({doubled, p2}, {});
    ADD_FAILURE() << "a file holding part 1/2 twice was merged whole";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("part 1/2 is in both " + doubled + " campaign 1 and " + doubled + " campaign 2"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("FILE:ID"), std::string::npos) << e.what();
  }
  try {
    out.merge_parts({doubled + ":3", p2}, {});
    ADD_FAILURE() << "campaign 3 of a file with campaigns 1 and 2 was merged";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("campaign 3 is not a campaign part of " + doubled + " (its parts are campaigns 1, 2)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(out.latest_campaign().has_value());
  const MergeSummary m = out.merge_parts({p2, doubled + ":2"}, {});
  EXPECT_EQ(m.recorded, m.jobs);
  EXPECT_EQ(out.digest(m.campaign_id), whole_digest);
  EXPECT_TRUE(out.inconsistencies(m.campaign_id).empty());
  EXPECT_EQ(parse_part_store(doubled + ":12").second, std::optional<std::int64_t>(12));
  EXPECT_EQ(parse_part_store(doubled).second, std::nullopt);
  EXPECT_THROW(parse_part_store(doubled + ":x"), StoreError);
  EXPECT_THROW(parse_part_store(doubled + ":"), StoreError);
}

TEST_F(StorePartsTest, RunFindsOnlyTheSameUnfinishedPartAndRowsOfAnotherPartAreInconsistent) {
  Store store(path_, Store::Mode::create);
  const std::int64_t one = store.create_campaign(sweep_, {}, std::nullopt, CampaignPart{1, 2});
  EXPECT_EQ(store.unfinished_campaign_of(sweep_, CampaignPart{1, 2}), one);
  EXPECT_EQ(store.unfinished_campaign_of(sweep_, CampaignPart{2, 2}), std::nullopt);
  EXPECT_EQ(store.unfinished_campaign_of(sweep_), std::nullopt);
  EXPECT_THROW(store.create_campaign(sweep_, {}, std::nullopt, CampaignPart{3, 2}), StoreError);
  EXPECT_THROW(store.create_campaign(sweep_, {}, std::nullopt, CampaignPart{1, 51}), StoreError);
  // A job row of another part (edited in by hand) is found.
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &h), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(h, "INSERT INTO jobs (campaign_id, job, encounter_index, condition_id, logic_id) VALUES (1, 30, 30, 0, 0)",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(h);
  const auto problems = store.inconsistencies(one);
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems.back().find("not of the campaign part 1/2 (first: job 30)"), std::string::npos) << problems.back();
  EXPECT_THROW(store.job_states(one), StoreError);
}

// With results in its campaign (issue 32: an empty campaign's digest shows nothing of them).
TEST_F(StoreV4Test, AVersion6StoreIsUpgradedToWholeCampaigns) {
  std::string digest_before;
  std::vector<nlohmann::json> metrics_before;
  {
    Store store(path_, Store::Mode::create);
    const std::int64_t id = store.create_campaign(sweep_, {});
    std::vector<std::uint64_t> jobs(sweep_.job_count());
    std::iota(jobs.begin(), jobs.end(), 0);
    std::mt19937_64 g(6);
    write_results(store, id, jobs, 40, [](std::uint64_t j) { return j % 17 == 0; }, g);
    digest_before = store.digest(id);
    metrics_before = store.metrics(id);
    ASSERT_EQ(store.progress(id).done + store.progress(id).failed, sweep_.job_count());
  }
  ASSERT_NO_FATAL_FAILURE(downgrade(path_, 6));
  expect_refused_read_only(path_, 6);
  Store upgraded(path_, Store::Mode::read_write);
  EXPECT_TRUE(upgraded.migrated());
  EXPECT_FALSE(upgraded.campaign(1).part.has_value());
  EXPECT_EQ(upgraded.progress(1).done + upgraded.progress(1).failed, sweep_.job_count());
  EXPECT_EQ(upgraded.digest(1), digest_before);
  EXPECT_EQ(upgraded.metrics(1), metrics_before);
  EXPECT_TRUE(upgraded.inconsistencies(1).empty());
}

// Schema 8 (issue 14): no stored result text. A version-7 store, which kept
// each result's canonical text beside its typed columns, is upgraded with the
// same digest, the same stored results and the same views; the text column is gone.
TEST_F(StoreV4Test, AVersion7StoreLosesItsStoredResultTextAndKeepsItsDigest) {
  std::string digest_before;
  std::vector<std::optional<StoredResult>> before;
  std::vector<nlohmann::json> metrics_before;
  {
    Store store(path_, Store::Mode::create);
    const std::int64_t id = store.create_campaign(sweep_, {});
    std::vector<std::uint64_t> jobs(sweep_.job_count());
    std::iota(jobs.begin(), jobs.end(), 0);
    std::mt19937_64 g(8);
    write_results(store, id, jobs, 50, [](std::uint64_t j) { return j % 13 == 0; }, g);
    digest_before = store.digest(id);
    metrics_before = store.metrics(id);
    for (std::uint64_t job : jobs) before.push_back(store.stored_result(id, job));
  }
  ASSERT_NO_FATAL_FAILURE(downgrade(path_, 7));
  auto has_text_column = [&] {
    sqlite3* h = nullptr;
    EXPECT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    const Rows rows = rows_of(h, "SELECT count(*) FROM pragma_table_info('results') WHERE name = 'canonical'");
    sqlite3_close(h);
    return rows.at(0).at(0).integer == 1;
  };
  ASSERT_TRUE(has_text_column());
  expect_refused_read_only(path_, 7);
  Store upgraded(path_, Store::Mode::read_write);
  EXPECT_TRUE(upgraded.migrated());
  EXPECT_FALSE(has_text_column());
  EXPECT_EQ(upgraded.digest(1), digest_before);
  EXPECT_EQ(upgraded.metrics(1), metrics_before);
  EXPECT_TRUE(upgraded.inconsistencies(1).empty());
  for (std::uint64_t job = 0; job < before.size(); ++job) {
    const auto now = upgraded.stored_result(1, job);
    ASSERT_TRUE(now.has_value() && before[job].has_value()) << job;
    EXPECT_EQ(now->ok, before[job]->ok) << job;
    EXPECT_EQ(now->error, before[job]->error) << job;
    if (now->ok) {
      EXPECT_EQ(canonical_result(now->result), canonical_result(before[job]->result)) << job;
    }
  }
}

// The upgrade drops the text only when the typed columns give it back: a
// version-7 row whose text disagrees with its columns stops the upgrade,
// naming the job and both texts, and leaves the store as it was.
TEST_F(StoreV4Test, AVersion7StoreWhoseTextDisagreesWithItsColumnsIsNotUpgraded) {
  {
    Store store(path_, Store::Mode::create);
    const std::int64_t id = store.create_campaign(sweep_, {});
    std::vector<std::uint64_t> jobs(sweep_.job_count());
    std::iota(jobs.begin(), jobs.end(), 0);
    std::mt19937_64 g(9);
    write_results(store, id, jobs, 50, [](std::uint64_t) { return false; }, g);
  }
  ASSERT_NO_FATAL_FAILURE(downgrade(path_, 7));
  ASSERT_NO_FATAL_FAILURE(exec_sql(path_, "UPDATE results SET canonical = replace(canonical, '\"conflicts\":', "
                                          "'\"conflicts\":9') WHERE job = 5"));
  const auto snapshot = [&] {
    sqlite3* h = nullptr;
    EXPECT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    Rows rows = rows_of(h, "SELECT sql FROM sqlite_master WHERE name = 'results'");
    for (auto& row : rows_of(h, "SELECT * FROM results ORDER BY job")) rows.push_back(row);
    for (auto& row : rows_of(h, "PRAGMA user_version")) rows.push_back(row);
    sqlite3_close(h);
    return rows;
  };
  const Rows before = snapshot();
  try {
    Store upgraded(path_, Store::Mode::read_write);
    ADD_FAILURE() << "a store whose text disagrees with its columns was upgraded";
  } catch (const StoreError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("schema upgrade to version 8"), std::string::npos) << what;
    EXPECT_NE(what.find("campaign 1, job 5"), std::string::npos) << what;
    EXPECT_NE(what.find("the store is unchanged"), std::string::npos) << what;
  }
  expect_same_rows(snapshot(), before, 0.0, "the store after the refused upgrade");
}

// Issue 27, item 2: a run without an alert has no first alert (time, tcpa,
// ranges), no conflict to clear and no feedback; the store holds NULL for
// them, not a 0 that avg() would read as a measurement. The result read back
// (and so the digest) is the one written, and a version-8 store's
// placeholders become NULL on upgrade, its digest and views unchanged.
TEST_F(StoreV4Test, FieldsWithoutValueAreNullAndAVersion8StoreIsUpgradedWithTheSameDigest) {
  std::vector<JobResult> written(sweep_.job_count());
  ResultsDigest expected(sweep_.digest_labels());
  std::string digest_before;
  std::vector<nlohmann::json> metrics_before;
  {
    Store store(path_, Store::Mode::create);
    const std::int64_t id = store.create_campaign(sweep_, {});
    WriteBatch batch;
    for (std::uint64_t job = 0; job < sweep_.job_count(); ++job) {
      JobResult& r = written[job];
      r.min_horizontal_m = 10.0 + job;
      r.min_vertical_m = 3.0;
      r.nmac_unequipped = job % 4 == 1;
      if (job % 3 == 0) {  // alerted: every value, a tcpa of exactly 0 too
        r.alert = true;
        r.conflicts = 1;
        r.first_alert_s = 12.0 + job;
        r.first_alert_tcpa_s = job % 2 == 0 ? 0.0 : 20.0 + 0.5 * job;
        r.first_alert_range_h_m = 900.0;
        r.first_alert_range_v_m = 40.0;
        r.feedback_availability = 0.75;
        r.feedback_error = job % 2 == 0 ? 0.0 : 0.1;
        r.clear_of_conflict = job % 2 == 0;
      }
      r.nmac = r.nmac_unequipped && !r.alert;  // missed detections
      r.outcome = classify_outcome(r.nmac_unequipped, r.alert, r.nmac);
      StoredResult stored;
      stored.job = job;
      stored.worker_id = "w";
      stored.ok = true;
      stored.result = r;
      batch.results.push_back(stored);
      expected.add(job, r);
    }
    store.write(id, batch);
    EXPECT_EQ(store.digest(id), expected.hex());
    digest_before = store.digest(id);
    metrics_before = store.metrics(id);
  }
  const std::string alert_fields =
      "first_alert_s, first_alert_tcpa_s, first_alert_range_h_m, first_alert_range_v_m, feedback_availability, "
      "feedback_error, clear_of_conflict";
  auto counts = [&] {
    sqlite3* h = nullptr;
    EXPECT_EQ(sqlite3_open_v2(path_.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    // Rows without an alert with a non-NULL alert field; rows with an alert with a NULL one; the mean tcpa.
    const Rows rows = rows_of(
        h, "SELECT (SELECT count(*) FROM results WHERE alert = 0 AND coalesce(" + alert_fields +
               ") IS NOT NULL), (SELECT count(*) FROM results WHERE alert = 1 AND (first_alert_s IS NULL OR "
               "first_alert_tcpa_s IS NULL OR first_alert_range_h_m IS NULL OR first_alert_range_v_m IS NULL OR "
               "feedback_availability IS NULL OR feedback_error IS NULL OR clear_of_conflict IS NULL)), "
               "(SELECT count(first_alert_tcpa_s) FROM results), (SELECT count(*) FROM results WHERE alert = 1)");
    sqlite3_close(h);
    return std::vector<std::int64_t>{rows.at(0).at(0).integer, rows.at(0).at(1).integer, rows.at(0).at(2).integer,
                                     rows.at(0).at(3).integer};
  };
  std::vector<std::int64_t> c = counts();
  EXPECT_EQ(c[0], 0) << "a run without an alert keeps a placeholder";
  EXPECT_EQ(c[1], 0) << "an alerted run lost a value";
  EXPECT_EQ(c[2], c[3]) << "avg(first_alert_tcpa_s) must average the alerted runs only";
  {
    const Store read(path_, Store::Mode::read_only);
    for (std::uint64_t job = 0; job < written.size(); ++job)
      EXPECT_EQ(read.stored_result(1, job)->result, written[job]) << job;
  }
  // A version-8 store (placeholders) is upgraded to the NULLs, digest, views and results unchanged.
  ASSERT_NO_FATAL_FAILURE(downgrade(path_, 8));
  EXPECT_GT(counts()[0], 0);
  expect_refused_read_only(path_, 8);
  {
    Store upgraded(path_, Store::Mode::read_write);
    EXPECT_TRUE(upgraded.migrated());
    EXPECT_EQ(upgraded.digest(1), digest_before);
    EXPECT_EQ(upgraded.metrics(1), metrics_before);
    EXPECT_TRUE(upgraded.inconsistencies(1).empty());
    for (std::uint64_t job = 0; job < written.size(); ++job)
      EXPECT_EQ(upgraded.stored_result(1, job)->result, written[job]) << job;
  }
  c = counts();
  EXPECT_EQ(c[0], 0);
  EXPECT_EQ(c[1], 0);
}

// Every double a result can carry comes back from its REAL column bit for
// bit, NaN as NULL and infinities included, so the digest made from the
// columns is the one made from the results as sent; all but -0.0, which
// SQLite gives back as 0.0 (schema_v8.sql), and which run_job therefore
// never gives.
TEST_F(StoreTest, ATypedResultComesBackBitForBitAndANegativeZeroAsZero) {
  Store store(path_, Store::Mode::create);
  const std::int64_t id = store.create_campaign(sweep_, {});
  const std::vector<double> values = {0.1, 1.0 / 3.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
                                      -123456.78901234567, 3.0, 1e22, std::numeric_limits<double>::infinity(),
                                      std::numeric_limits<double>::quiet_NaN(), -0.0};
  WriteBatch batch;
  for (std::size_t k = 0; k < values.size(); ++k) {
    StoredResult r;
    r.job = k;
    r.worker_id = "w";
    r.ok = true;
    r.result.alert = true;
    r.result.conflicts = 1;
    r.result.outcome = Outcome::fa;
    r.result.first_alert_tcpa_s = values[k];
    r.result.min_horizontal_m = values[k] > 0 ? values[k] : 1.5;
    batch.results.push_back(r);
  }
  store.write(id, batch);
  for (std::size_t k = 0; k < values.size(); ++k) {
    const auto back = store.stored_result(id, k);
    ASSERT_TRUE(back.has_value() && back->ok) << k;
    const double got = back->result.first_alert_tcpa_s;
    if (std::isnan(values[k])) {
      EXPECT_TRUE(std::isnan(got)) << k;
    } else if (values[k] == 0.0) {
      EXPECT_EQ(got, 0.0);
      EXPECT_FALSE(std::signbit(got)) << "SQLite keeps -0.0 as the integer 0";
    } else {
      EXPECT_EQ(std::memcmp(&got, &values[k], sizeof got), 0) << k << ": " << values[k] << " came back as " << got;
      EXPECT_EQ(back->result.min_horizontal_m, batch.results[k].result.min_horizontal_m) << k;
    }
    if (values[k] != 0.0) {
      EXPECT_EQ(canonical_result(back->result), canonical_result(batch.results[k].result)) << k;
    }
  }
}

}  // namespace
}  // namespace cafarm::store

namespace cafarm::store {
namespace {

std::string source_file_text(const std::string& relative) {
  std::ifstream in(std::string(CAFARM_SOURCE_DIR) + "/" + relative, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Issue 27 item 10: the pages that name the schema version name this build's.
TEST(SchemaDocs, SchemaMdAndFarmMdNameKSchemaVersion) {
  const std::string v = std::to_string(kSchemaVersion), previous = std::to_string(kSchemaVersion - 1);
  const std::string schema = source_file_text("docs/schema.md");
  ASSERT_FALSE(schema.empty());
  for (const std::string& phrase :
       {"# The campaign store (SQLite schema, version " + v + ")", "is the schema version (" + v + ")",
        "`kSchemaVersion` in `schema/store.hpp` is " + v + " ", "from 1 to " + previous + " (see Versioning)",
        "A store of an older version, from 1 to " + previous + ", is upgraded", "version " + v + ": "})
    EXPECT_NE(schema.find(phrase), std::string::npos) << "docs/schema.md does not say: " << phrase;
  const std::string farm = source_file_text("docs/farm.md");
  EXPECT_NE(farm.find("`schema/schema_v2.sql` .. `schema/schema_v" + v + ".sql`"), std::string::npos)
      << "docs/farm.md's Code section lists the upgrades up to another version";
  // The upgrade file of this version is there, and none beyond it.
  EXPECT_TRUE(std::filesystem::exists(std::string(CAFARM_SOURCE_DIR) + "/schema/schema_v" + v + ".sql"));
  EXPECT_FALSE(std::filesystem::exists(std::string(CAFARM_SOURCE_DIR) + "/schema/schema_v" +
                                       std::to_string(kSchemaVersion + 1) + ".sql"));
}

// Stores written by the real older builds (issue 32, item 3), not by downgrade():
// tests/data/stores/v<N>/campaign.db, made by the commit its README.md names with
// `cafarm run` on a small sweep, with that build's own `cafarm digest` and metrics
// view beside it. Copied, refused read-only, upgraded by this build: the digest is
// the pinned one (the old build's, until a change of the digest's text moves it:
// tests/pinned_digests.hpp), the metrics view prints what the old build printed (every
// column it had, the same text in every row),
// and the campaign is whole and consistent.
TEST_F(StoreTest, StoresWrittenByOlderBuildsAreUpgradedWithTheirDigestAndViews) {
  for (const pinned::OlderStore& old : pinned::kOlderStores) {
    SCOPED_TRACE("schema version " + std::to_string(old.version));
    const std::string dir = std::string(CAFARM_SOURCE_DIR) + "/tests/data/stores/v" + std::to_string(old.version);
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix);
    std::filesystem::copy_file(dir + "/campaign.db", path_);
    expect_refused_read_only(path_, old.version);
    Store upgraded(path_, Store::Mode::read_write);
    EXPECT_TRUE(upgraded.migrated());
    const std::int64_t id = *upgraded.latest_campaign();
    const std::string now = upgraded.digest(id);
    EXPECT_EQ(now, old.digest.sha256) << old.digest.name << ": now: " << now
                                      << " (update procedure: tests/pinned_digests.hpp)";
    EXPECT_TRUE(upgraded.inconsistencies(id).empty());
    const Progress p = upgraded.progress(id);
    EXPECT_EQ(p.done, p.total);
    EXPECT_GT(p.total, 0u);
    // Every column the old build's metrics view printed, with the same text in every row (a
    // later version's view may add columns: schema 2 added nm_res and the condition's noise).
    std::ostringstream metrics;
    upgraded.query_csv(pinned::kOlderStoreMetricsQuery, metrics);
    std::ifstream expected_file(dir + "/metrics.csv");
    std::stringstream expected;
    expected << expected_file.rdbuf();
    const auto table = [](const std::string& csv) {  // rows of {column: text}; no quoted commas in these views
      std::vector<std::map<std::string, std::string>> rows;
      std::istringstream in(csv);
      std::vector<std::string> header;
      for (std::string line; std::getline(in, line);) {
        std::vector<std::string> cells;
        std::istringstream fields(line);
        for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
        if (line.ends_with(",")) cells.emplace_back();
        if (header.empty()) {
          header = cells;
          continue;
        }
        std::map<std::string, std::string>& row = rows.emplace_back();
        for (std::size_t c = 0; c < header.size(); ++c) row[header[c]] = c < cells.size() ? cells[c] : "";
      }
      return rows;
    };
    const auto before = table(expected.str()), after = table(metrics.str());
    ASSERT_EQ(after.size(), before.size()) << metrics.str();
    ASSERT_FALSE(before.empty());
    // A metric without a denominator, which schema 1's view printed as 0, is NULL since schema 2.
    const auto denominator = [](const std::string& column) -> std::string {
      if (column.rfind("rr", 0) == 0) return "necessary_alerts";
      if (column.rfind("pr_nmac", 0) == 0) return "n";
      for (const char* m : {"pr_ua", "pr_sc", "pr_coc", "e_ava", "e_err"})
        if (column.rfind(m, 0) == 0) return "alerts";
      return "";
    };
    for (std::size_t r = 0; r < before.size(); ++r)
      for (const auto& [column, text] : before[r]) {
        ASSERT_TRUE(after[r].count(column)) << "row " << r << ": no column " << column << " after the upgrade";
        const std::string d = denominator(column);
        if (old.version < 2 && text == "0" && after[r].at(column).empty() && !d.empty() && before[r].at(d) == "0")
          continue;
        EXPECT_EQ(after[r].at(column), text) << "row " << r << ", column " << column;
      }
  }
}

}  // namespace
}  // namespace cafarm::store
