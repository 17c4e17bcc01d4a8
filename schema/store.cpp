#include "store.hpp"

#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <mutex>
#include <ostream>
#include <random>
#include <sstream>
#include <thread>
#include <type_traits>
#include <unordered_map>

#include "core/build_info.hpp"
#include "core/printable.hpp"
#include "evaluation/digest.hpp"
#include "evaluation/metrics.hpp"
#include "schema_sql.hpp"

namespace cafarm::store {

namespace {

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

JobState state_from(const std::string& s) {
  if (s == "leased") return JobState::leased;
  if (s == "done") return JobState::done;
  if (s == "failed") return JobState::failed;
  return JobState::pending;
}

// A prepared statement; every step is checked.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK)
      throw StoreError(std::string("SQLite: cannot prepare statement: ") + sqlite3_errmsg(db));
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& bind(int i, std::int64_t v) { return ok(sqlite3_bind_int64(s_, i, v)); }
  Stmt& bind(int i, std::uint64_t v) { return ok(sqlite3_bind_int64(s_, i, static_cast<std::int64_t>(v))); }
  Stmt& bind(int i, int v) { return ok(sqlite3_bind_int64(s_, i, v)); }
  Stmt& bind(int i, bool v) { return ok(sqlite3_bind_int64(s_, i, v ? 1 : 0)); }
  Stmt& bind(int i, double v) { return ok(sqlite3_bind_double(s_, i, v)); }
  Stmt& bind(int i, const std::string& v) {
    return ok(sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  Stmt& bind_null(int i) { return ok(sqlite3_bind_null(s_, i)); }
  // Returns true while a row is available.
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw StoreError(std::string("SQLite: ") + sqlite3_errmsg(db_));
  }
  void run() {
    step();
    reset();
  }
  void reset() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  std::int64_t i64(int c) const { return sqlite3_column_int64(s_, c); }
  double f64(int c) const { return sqlite3_column_double(s_, c); }
  bool null(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(s_, c);
    return p == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(s_, c));
  }
  sqlite3_stmt* get() { return s_; }
  int columns() const { return sqlite3_column_count(s_); }
  std::string column_name(int c) const { return sqlite3_column_name(s_, c); }
  // Binds column `c` of `row` (its current row) as it is: type and bits.
  Stmt& bind_column(int i, const Stmt& row, int c) { return ok(sqlite3_bind_value(s_, i, sqlite3_column_value(row.s_, c))); }

 private:
  Stmt& ok(int rc) {
    if (rc != SQLITE_OK) throw StoreError(std::string("SQLite: cannot bind: ") + sqlite3_errmsg(db_));
    return *this;
  }
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

// The typed result columns, one per JobResult field in for_each_result_field's
// order (the column is the field's name): "nmac_unequipped, nmac, ...".
const std::string& result_columns() {
  static const std::string columns = [] {
    std::string out;
    JobResult r;
    for_each_result_field(r, [&](const char* name, const auto&) { out += (out.empty() ? "" : ", ") + std::string(name); });
    return out;
  }();
  return columns;
}

// The result a row's typed columns hold, read from column `first` on in
// result_columns()' order. A REAL column gives back the double it was given
// (schema_v8.sql). NULL is a field without a value (result_field_has_value,
// schema_v9.sql: JobResult's default, which the canonical text writes as it
// always did) or else what SQLite keeps of a NaN. `alert` comes before the
// fields that can lack a value.
JobResult result_from_row(const Stmt& row, int first) {
  JobResult r;
  static const JobResult defaults;
  int column = first;
  for_each_result_field(r, defaults, [&](const char* name, auto& value, const auto& fallback) {
    using T = std::decay_t<decltype(value)>;
    if (row.null(column) && !r.alert && result_field_describes_alert(name))
      value = fallback;
    else if constexpr (std::is_same_v<T, Outcome>)
      value = outcome_from_name(row.text(column));
    else if constexpr (std::is_same_v<T, bool>)
      value = row.i64(column) != 0;
    else if constexpr (std::is_same_v<T, int>)
      value = static_cast<int>(row.i64(column));
    else
      value = row.null(column) ? std::numeric_limits<double>::quiet_NaN() : row.f64(column);
    ++column;
  });
  return r;
}

// (condition_id, logic_id): one group of a campaign's totals.
using GroupKey = std::pair<std::int64_t, std::int64_t>;

// One group's totals (schema_v4.sql: result_totals and emergency_totals).
struct GroupTotals {
  std::uint64_t results = 0;   // stored results, failed ones too
  double sum_elapsed_s = 0.0;  // their run_job time [s]
  OutcomeCounts counts;        // the successful ones
};

// Adds the results Store::write stores to their groups' totals, in its
// transaction: each group's row is read once, the results are added in the
// order they are stored (so a sum is the running sum of a scan in that
// order) and flush() writes the rows back.
class TotalsAdder {
 public:
  TotalsAdder(sqlite3* db, std::int64_t campaign) : db_(db), campaign_(campaign) {}
  void add(const GroupKey& group, const StoredResult& r) {
    auto it = groups_.find(group);
    if (it == groups_.end()) it = groups_.emplace(group, load(group)).first;
    GroupTotals& t = it->second;
    ++t.results;
    t.sum_elapsed_s += r.elapsed_s;
    if (r.ok) t.counts.add(r.result);
  }
  void flush() {
    Stmt totals(db_,
                "UPDATE result_totals SET results = ?, sum_elapsed_s = ?, n = ?, cr = ?, cd = ?, fa = ?, md = ?, "
                "\"in\" = ?, la = ?, secondary_conflicts = ?, clear_of_conflict = ?, sum_feedback_availability = ?, "
                "sum_feedback_error = ? WHERE campaign_id = ? AND condition_id = ? AND logic_id = ?");
    Stmt emergency(db_,
                   "UPDATE emergency_totals SET n = ?, nmac = ? "
                   "WHERE campaign_id = ? AND condition_id = ? AND logic_id = ? AND emergency_id = ?");
    for (const auto& [group, t] : groups_) {
      const OutcomeCounts& c = t.counts;
      totals.bind(1, t.results).bind(2, t.sum_elapsed_s).bind(3, c.n).bind(4, c.cr).bind(5, c.cd).bind(6, c.fa);
      totals.bind(7, c.md).bind(8, c.in).bind(9, c.la).bind(10, c.secondary_conflicts).bind(11, c.clear_of_conflict);
      totals.bind(12, c.sum_feedback_availability).bind(13, c.sum_feedback_error);
      totals.bind(14, campaign_).bind(15, group.first).bind(16, group.second);
      totals.run();
      for (std::size_t e = 0; e < kEmergencyConditions.size(); ++e) {
        emergency.bind(1, c.emergencies[e]).bind(2, c.emergency_nmacs[e]).bind(3, campaign_).bind(4, group.first);
        emergency.bind(5, group.second).bind(6, static_cast<std::int64_t>(e));
        emergency.run();
      }
    }
    groups_.clear();
  }

 private:
  GroupTotals load(const GroupKey& group) const {
    GroupTotals t;
    Stmt s(db_,
           "SELECT results, sum_elapsed_s, n, cr, cd, fa, md, \"in\", la, secondary_conflicts, clear_of_conflict, "
           "sum_feedback_availability, sum_feedback_error FROM result_totals "
           "WHERE campaign_id = ? AND condition_id = ? AND logic_id = ?");
    s.bind(1, campaign_).bind(2, group.first).bind(3, group.second);
    // Made with the campaign; missing only in a store edited outside cafarm.
    if (!s.step())
      throw StoreError("campaign " + std::to_string(campaign_) + " has no totals for condition " +
                       std::to_string(group.first) + ", logic " + std::to_string(group.second) +
                       " (table result_totals edited outside cafarm?)");
    auto count = [&](int column) { return static_cast<std::uint64_t>(s.i64(column)); };
    OutcomeCounts& c = t.counts;
    t.results = count(0);
    t.sum_elapsed_s = s.f64(1);
    c.n = count(2);
    c.cr = count(3);
    c.cd = count(4);
    c.fa = count(5);
    c.md = count(6);
    c.in = count(7);
    c.la = count(8);
    c.secondary_conflicts = count(9);
    c.clear_of_conflict = count(10);
    c.sum_feedback_availability = s.f64(11);
    c.sum_feedback_error = s.f64(12);
    Stmt e(db_,
           "SELECT emergency_id, n, nmac FROM emergency_totals WHERE campaign_id = ? AND condition_id = ? AND logic_id = ?");
    e.bind(1, campaign_).bind(2, group.first).bind(3, group.second);
    while (e.step()) {
      const auto index = static_cast<std::size_t>(e.i64(0));
      if (index >= kEmergencyConditions.size()) continue;  // the schema has exactly kEmergencyConditions
      c.emergencies[index] = static_cast<std::uint64_t>(e.i64(1));
      c.emergency_nmacs[index] = static_cast<std::uint64_t>(e.i64(2));
    }
    return t;
  }
  sqlite3* db_;
  std::int64_t campaign_;
  std::map<GroupKey, GroupTotals> groups_;
};

// How long a statement waits for another connection's lock [ms]; creating a
// campaign waits longer (create_campaign).
constexpr int kLockWaitMs = 10'000;
constexpr int kCreateLockWaitMs = 120'000;

// Whether `path` exists; throws StoreError for anything but a regular file
// (symbolic links followed): reading a FIFO's header would wait for a writer
// for ever (issue 26, item 8: `cafarm merge` of a FIFO hung).
bool file_exists(const std::string& path, off_t* size) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return false;
  if (!S_ISREG(st.st_mode)) {
    const char* kind = S_ISFIFO(st.st_mode)  ? "a FIFO"
                       : S_ISDIR(st.st_mode) ? "a directory"
                       : S_ISCHR(st.st_mode) ? "a character device"
                       : S_ISBLK(st.st_mode) ? "a block device"
                       : S_ISSOCK(st.st_mode) ? "a socket"
                                              : "another kind of file";
    throw StoreError(path + ": not a regular file (" + kind + "); a cafarm store is an SQLite file");
  }
  if (size != nullptr) *size = st.st_size;
  return true;
}

std::string random_token() {
  std::random_device rd;
  std::mt19937_64 g((static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
                    static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << g();
  return s.str();
}

// Jobs recorded as done or failed without their result row (completion_problems, inconsistencies).
constexpr const char* kRecordedWithoutResultSql =
    "SELECT count(*), min(j.job) FROM jobs j LEFT JOIN results r ON r.campaign_id = j.campaign_id AND r.job = j.job "
    "WHERE j.campaign_id = ? AND j.state IN ('done', 'failed') AND r.job IS NULL";
constexpr const char* kRecordedWithoutResult = "job(s) recorded as done or failed have no result";

// One check of a campaign's rows: `sql` (campaign id bound to ?) counts the
// rows at fault and names the first job; a count above 0 adds
// "<count> <what> (first: job <job>)" to `out`.
void count_rows(sqlite3* db, std::int64_t id, std::vector<std::string>& out, const char* sql, const std::string& what) {
  Stmt s(db, sql);
  s.bind(1, id);
  if (s.step() && s.i64(0) > 0)
    out.push_back(std::to_string(s.i64(0)) + " " + what + " (first: job " + std::to_string(s.i64(1)) + ")");
}

}  // namespace

Store::Store(const std::string& path, Mode mode) : path_(path), mode_(mode) {
  // No memory statistics: with them SQLite takes a global mutex around every
  // allocation (6 % of the coordinator's writer thread, perf of farm_throughput).
  // Only possible before SQLite is first used in the process; later it is refused, harmlessly.
  [[maybe_unused]] static const int no_memory_statistics = sqlite3_config(SQLITE_CONFIG_MEMSTATUS, 0);
  off_t size = 0;
  const bool exists = file_exists(path, &size);
  if (!exists && mode != Mode::create) throw StoreError(path + ": no such database file");
  const bool fresh = mode == Mode::create && (!exists || size == 0);
  // No per-call connection mutex (SQLite's "multi-thread" mode for this
  // connection): a Store is used by one thread at a time (the coordinator
  // hands it to its StoreWriter and takes it back with drain()), and the
  // mutex SQLite otherwise takes and releases around every call was 16 % of
  // the writer thread's time (issue 14, perf of farm_throughput).
  int flags = (mode == Mode::read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE) | SQLITE_OPEN_NOMUTEX;
  if (fresh) flags |= SQLITE_OPEN_CREATE;
  if (!fresh) {
    // Refuse what is not an SQLite file before SQLite touches it.
    std::ifstream in(path, std::ios::binary);
    char header[16] = {};
    in.read(header, sizeof header);
    if (in.gcount() != 16 || std::memcmp(header, "SQLite format 3", 16) != 0)
      throw StoreError(path + ": not a cafarm database (not an SQLite file, or its header is damaged)");
  }
  if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError(path + ": cannot open: " + message);
  }
  sqlite3_busy_timeout(db_, kLockWaitMs);
  try {
    // A file with no table yet (another process creating the same store has
    // just made it) is created here too; init_schema sorts out who goes first.
    auto holds_no_table = [&] {
      try {
        return table_count() == 0;
      } catch (const StoreError& e) {
        throw StoreError(path + ": database is corrupt or truncated (" + e.what() + ")");
      }
    };
    if (fresh || (mode == Mode::create && holds_no_table())) {
      // 16 KiB pages (SQLite's default is 4 KiB): a result row is about 900
      // bytes, and the coordinator's commits and checkpoints write about 15 %
      // less per result with the larger page (docs/assumptions/farm.md). Only
      // a new file takes it; an existing store keeps its page size.
      exec(("PRAGMA page_size = " + std::to_string(kPageSizeBytes)).c_str());
      set_wal_mode();
      init_schema();
    } else if (const int version = check_header(); version < kSchemaVersion) {
      // An older store: upgraded when opened for writing; a read-only command says how.
      if (mode == Mode::read_only)
        throw StoreError(path + ": database schema version " + std::to_string(version) + ", this cafarm reads version " +
                         std::to_string(kSchemaVersion) + ": upgrade it with `cafarm migrate --db " + path +
                         "` (its results are kept; views, tables and columns are added)");
      migrate_older();
    }
    if (mode != Mode::read_only) exec("PRAGMA synchronous = NORMAL");
    // 64 MiB of pages (default 2 MiB): the coordinator's batches touch the
    // jobs and results b-trees all over, and re-read pages cost a pread each.
    exec("PRAGMA cache_size = -65536");
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Store::~Store() { sqlite3_close(db_); }

void Store::exec(const char* sql) const {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string message = error != nullptr ? error : sqlite3_errmsg(db_);
    sqlite3_free(error);
    throw StoreError(path_ + ": " + message);
  }
}

void Store::in_transaction(const std::function<void()>& body) {
  exec("BEGIN IMMEDIATE");
  try {
    body();
    exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

int Store::check_header() const {
  // Read-only checks: nothing here writes to the file.
  try {
    Stmt app(db_, "PRAGMA application_id");
    app.step();
    const std::int64_t application_id = app.i64(0);
    Stmt version(db_, "PRAGMA user_version");
    version.step();
    const std::int64_t user_version = version.i64(0);
    if (application_id != kApplicationId)
      throw StoreError(path_ + ": not a cafarm database (application_id " + std::to_string(application_id) + ")");
    if (user_version < 1 || user_version > kSchemaVersion)
      throw StoreError(path_ + ": database schema version " + std::to_string(user_version) +
                       ", but this cafarm reads version " + std::to_string(kSchemaVersion) +
                       " (and upgrades versions 1 to " + std::to_string(kSchemaVersion - 1) + ")");
    Stmt check(db_, "PRAGMA quick_check");
    std::string first;
    int rows = 0;
    while (check.step()) {
      if (rows++ == 0) first = check.text(0);
    }
    if (rows != 1 || first != "ok") throw StoreError(path_ + ": database is corrupt: " + first);
    return static_cast<int>(user_version);
  } catch (const StoreError& e) {
    const std::string what = e.what();
    if (what.rfind(path_, 0) == 0) throw;
    throw StoreError(path_ + ": database is corrupt or truncated (" + what + ")");
  }
}

void Store::set_wal_mode() {
  // Two creators of one new file may both try to switch it to WAL; SQLite
  // refuses the loser as "locked" without waiting, so it looks again.
  for (int attempt = 0;; ++attempt) {
    {
      Stmt journal(db_, "PRAGMA journal_mode");
      if (journal.step() && journal.text(0) == "wal") return;
    }
    try {
      exec("PRAGMA journal_mode = WAL");
      return;
    } catch (const StoreError&) {
      if (attempt >= 200) throw;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

std::int64_t Store::table_count() const {
  Stmt s(db_, "SELECT count(*) FROM sqlite_master");
  s.step();
  return s.i64(0);
}

void Store::init_schema() {
  // Under the write lock: another process creating the same new file at the
  // same moment has either made the schema already (then this one only
  // checks it) or waits for this transaction (issue 12: two `cafarm run` on
  // one new store).
  bool made_by_another = false;
  in_transaction([&] {
    Stmt tables(db_, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'campaigns'");
    tables.step();
    made_by_another = tables.i64(0) > 0;
    if (made_by_another) return;
    exec(detail::kSchemaV1Sql);
    exec(detail::kSchemaV2Sql);
    exec(detail::kSchemaV3Sql);
    exec(detail::kSchemaV4Sql);
    exec(detail::kSchemaV5Sql);
    rewrite_checks();
    exec(detail::kSchemaV7Sql);
    drop_result_text();
    exec(detail::kSchemaV9Sql);
  });
  if (made_by_another && check_header() < kSchemaVersion) migrate_older();
}

void Store::migrate_older() {
  std::int64_t version = 0;
  in_transaction([&] {
    // Another process may have upgraded it between the check and the lock.
    Stmt v(db_, "PRAGMA user_version");
    v.step();
    version = v.i64(0);
    if (version < 2) exec(detail::kSchemaV2Sql);
    if (version < 3) exec(detail::kSchemaV3Sql);
    if (version < 4) exec(detail::kSchemaV4Sql);
    if (version < 5) {
      exec(detail::kSchemaV5Sql);
      fill_resolved_parameters();
    }
    if (version < 6) rewrite_checks();
    if (version < 7) exec(detail::kSchemaV7Sql);
    if (version < 8) drop_result_text();
    if (version < 9) exec(detail::kSchemaV9Sql);
  });
  migrated_ = version < kSchemaVersion;
}

void Store::edit_table_text(const char* sql) {
  // SQLite's documented way to change what it cannot ALTER when every row
  // already satisfies the change (lang_altertable.html, "Making Other Kinds
  // Of Table Schema Changes"): `sql` edits sqlite_master under
  // writable_schema, then schema_version + 1 makes every connection read the
  // new text.
  Stmt before(db_, "PRAGMA schema_version");
  before.step();
  const std::int64_t schema_version = before.i64(0);
  exec(sql);
  exec(("PRAGMA schema_version = " + std::to_string(schema_version + 1)).c_str());
}

void Store::rewrite_checks() {
  edit_table_text(detail::kSchemaV6Sql);
  Stmt left(db_,
            "SELECT group_concat(name, ', ') FROM sqlite_master WHERE type = 'table' AND "
            "name IN ('jobs', 'results', 'workers') AND instr(sql, ' IN (''') > 0");
  left.step();
  if (!left.null(0))
    throw StoreError(path_ + ": schema upgrade to version 6: the CHECK constraints of " + left.text(0) +
                     " are not the ones this cafarm made (edited outside cafarm?); the store is unchanged");
}

void Store::drop_result_text() {
  // Only if nothing is lost: every success has an outcome and every failure
  // none (the new CHECK), and every stored text is the one its typed columns
  // give, so every digest stays what it was (schema_v8.sql).
  const std::string unchanged = "; the store is unchanged (this cafarm cannot upgrade it; the cafarm that made it still reads it)";
  Stmt split(db_,
             "SELECT count(*), min(campaign_id), min(job) FROM results WHERE (error IS NULL) <> (outcome IS NOT NULL)");
  split.step();
  if (split.i64(0) > 0)
    throw StoreError(path_ + ": schema upgrade to version 8: " + std::to_string(split.i64(0)) +
                     " result row(s) with an outcome and an error, or neither (first: campaign " +
                     std::to_string(split.i64(1)) + ", job " + std::to_string(split.i64(2)) + ")" + unchanged);
  Stmt rows(db_, ("SELECT campaign_id, job, canonical, " + result_columns() + " FROM results WHERE error IS NULL").c_str());
  while (rows.step()) {
    const std::string made = canonical_result(result_from_row(rows, 3));
    if (made != rows.text(2))
      throw StoreError(path_ + ": schema upgrade to version 8: the stored result text of campaign " +
                       std::to_string(rows.i64(0)) + ", job " + std::to_string(rows.i64(1)) + " (" + rows.text(2) +
                       ") is not the one its typed columns give (" + made + ")" + unchanged);
  }
  edit_table_text(detail::kSchemaV8Sql);
  Stmt left(db_, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'results' AND "
                 "instr(sql, 'CHECK ((error IS NULL) = (outcome IS NOT NULL))') = 0");
  left.step();
  if (left.i64(0) > 0)
    throw StoreError(path_ + ": schema upgrade to version 8: the CHECK constraint of results is not the one this "
                     "cafarm made (edited outside cafarm?)" + unchanged);
  exec("ALTER TABLE results DROP COLUMN canonical; PRAGMA user_version = 8");
}

void Store::fill_resolved_parameters() {
  // The campaigns stored before version 5 (schema_v5.sql), from their sweeps.
  Stmt campaigns(db_, "SELECT campaign_id, sweep_json FROM campaigns ORDER BY campaign_id");
  Stmt cond(db_, "UPDATE conditions SET parameters_json = ? WHERE campaign_id = ? AND condition_id = ?");
  Stmt logic(db_, "UPDATE logics SET kind = ?, parameters_json = ? WHERE campaign_id = ? AND logic_id = ?");
  while (campaigns.step()) {
    const std::int64_t id = campaigns.i64(0);
    Sweep sweep;
    try {
      sweep = sweep_from_json(campaigns.text(1));
    } catch (const std::exception& e) {
      throw StoreError(path_ + ": campaign " + std::to_string(id) + ": its stored sweep does not parse: " + e.what());
    }
    for (std::size_t i = 0; i < sweep.conditions.size(); ++i) {
      cond.bind(1, sweep.conditions[i].resolved_parameters().dump()).bind(2, id).bind(3, static_cast<std::int64_t>(i));
      cond.run();
    }
    for (std::size_t i = 0; i < sweep.logics.size(); ++i) {
      nlohmann::json resolved;
      try {
        resolved = sweep.resolved_logic(i);
      } catch (const std::exception&) {
        continue;  // a name this cafarm no longer knows: its row keeps NULL, not a guess
      }
      logic.bind(1, resolved.at("kind").get<std::string>()).bind(2, resolved.at("parameters").dump());
      logic.bind(3, id).bind(4, static_cast<std::int64_t>(i));
      logic.run();
    }
  }
}

std::int64_t Store::create_campaign(const Sweep& sweep, const EncounterSampler& sampler,
                                    std::optional<int> local_workers, std::optional<CampaignPart> part,
                                    bool refuse_unfinished) {
  if (mode_ == Mode::read_only) throw StoreError(path_ + ": opened read-only");
  std::int64_t id = 0;
  // Another creator's transaction holds the write lock while it expands its
  // sweep (36.7 s at 10^7 encounters, docs/farm.md): wait for it, so that this
  // one then finds its campaign and refuses with the resume hint instead of
  // "database is locked" after the usual 10 s.
  sqlite3_busy_timeout(db_, kCreateLockWaitMs);
  struct RestoreTimeout {
    sqlite3* db;
    ~RestoreTimeout() { sqlite3_busy_timeout(db, kLockWaitMs); }
  } restore{db_};
  in_transaction([&] {
    // Under the write lock: a look before it would let two creators both see none.
    if (const auto open = refuse_unfinished ? unfinished_campaign_of(sweep, part) : std::nullopt)
      throw UnfinishedCampaignError(path_ + " already holds campaign " + std::to_string(*open) + " of this sweep" +
                                        (part ? " (part " + part->text() + ")" : std::string()) + ", unfinished",
                                    *open);
    id = insert_campaign(sweep, sampler, local_workers, part);
  });
  return id;
}

std::int64_t Store::insert_campaign(const Sweep& sweep, const EncounterSampler& sampler,
                                    std::optional<int> local_workers, std::optional<CampaignPart> part, bool job_rows) {
  if (part && !part->valid_for(sweep.encounter_count))
    throw StoreError(path_ + ": part " + part->text() + " of a sweep of " + std::to_string(sweep.encounter_count) +
                     " encounters: allowed K/N with 1 <= K <= N <= the encounter count");
  std::int64_t id = 0;
  {
    Stmt c(db_,
           "INSERT INTO campaigns (name, token, sweep_json, seed, encounter_count, job_count, step_s, local_workers, "
           "cafarm_version, part, parts) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    c.bind(1, sweep.name).bind(2, random_token()).bind(3, sweep_to_json(sweep)).bind(4, sweep.seed);
    c.bind(5, sweep.encounter_count).bind(6, sweep.job_count()).bind(7, sweep.step_s);
    if (local_workers) c.bind(8, static_cast<std::int64_t>(*local_workers));
    c.bind(9, cafarm_build());  // campaigns.cafarm_version: as `cafarm --version` prints it
    if (part) c.bind(10, part->index).bind(11, part->count);
    c.run();
    id = sqlite3_last_insert_rowid(db_);

    Stmt cond(db_,
              "INSERT INTO conditions (campaign_id, condition_id, name, field_of_regard, noise, noise_level, "
              "roll_stabilised_for, intruder_disturbance, parameters_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (std::size_t i = 0; i < sweep.conditions.size(); ++i) {
      const ConditionSpec& s = sweep.conditions[i];
      cond.bind(1, id).bind(2, static_cast<std::int64_t>(i)).bind(3, s.name).bind(4, s.field_of_regard);
      cond.bind(5, s.noise).bind(6, s.noise_level).bind(7, s.roll_stabilised_for).bind(8, s.intruder_disturbance);
      cond.bind(9, s.resolved_parameters().dump());
      cond.run();
    }
    Stmt logic(db_, "INSERT INTO logics (campaign_id, logic_id, name, kind, parameters_json) VALUES (?, ?, ?, ?, ?)");
    for (std::size_t i = 0; i < sweep.logics.size(); ++i) {
      const nlohmann::json resolved = sweep.resolved_logic(i);
      logic.bind(1, id).bind(2, static_cast<std::int64_t>(i)).bind(3, sweep.logics[i].name);
      logic.bind(4, resolved.at("kind").get<std::string>()).bind(5, resolved.at("parameters").dump());
      logic.run();
    }
    // Every group's totals start at zero (schema_v4.sql); write() adds to them.
    Stmt totals(db_,
                "INSERT INTO result_totals (campaign_id, condition_id, logic_id) SELECT c.campaign_id, c.condition_id, "
                "l.logic_id FROM conditions AS c JOIN logics AS l ON l.campaign_id = c.campaign_id WHERE c.campaign_id = ?");
    totals.bind(1, id);
    totals.run();
    Stmt emergency_totals(db_,
                          "INSERT INTO emergency_totals (campaign_id, condition_id, logic_id, emergency_id) "
                          "SELECT c.campaign_id, c.condition_id, l.logic_id, e.emergency_id FROM conditions AS c "
                          "JOIN logics AS l ON l.campaign_id = c.campaign_id CROSS JOIN emergency_conditions AS e "
                          "WHERE c.campaign_id = ?");
    emergency_totals.bind(1, id);
    emergency_totals.run();
    // A part has rows for its own encounters and jobs only (schema_v7.sql).
    const CampaignPart whole;
    const std::uint64_t first = part.value_or(whole).first_encounter(sweep.encounter_count);
    const std::uint64_t end = part.value_or(whole).end_encounter(sweep.encounter_count);
    Stmt enc(db_,
             "INSERT INTO encounters (campaign_id, encounter_index, encounter_class, vmd_bin, hmd_m, vmd_m, "
             "approach_angle_rad, altitude_m, tca_s, variables_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (std::uint64_t i = first; i < end; ++i) {
      enc.bind(1, id).bind(2, i);
      std::optional<EncounterRow> row;
      if (sampler) row = sampler(sweep.seed, i);
      if (row) {
        enc.bind(3, row->encounter_class).bind(4, row->vmd_bin).bind(5, row->hmd_m).bind(6, row->vmd_m);
        enc.bind(7, row->approach_angle_rad).bind(8, row->altitude_m).bind(9, row->tca_s).bind(10, row->variables_json);
      }
      enc.run();
    }
    if (job_rows) insert_job_rows(id, sweep, first, end);
  }
  return id;
}

void Store::insert_job_rows(std::int64_t id, const Sweep& sweep, std::uint64_t first, std::uint64_t end) {
  Stmt job(db_, "INSERT INTO jobs (campaign_id, job, encounter_index, condition_id, logic_id) VALUES (?, ?, ?, ?, ?)");
  const JobNumbering numbering = sweep.numbering();
  for (std::uint64_t group = 0; group < sweep.group_count(); ++group) {
    for (std::uint64_t e = first; e < end; ++e) {
      const std::uint64_t j = numbering.job(group, e);
      job.bind(1, id).bind(2, j).bind(3, e).bind(4, numbering.condition(j)).bind(5, numbering.logic(j));
      job.run();
    }
  }
}

std::optional<std::int64_t> Store::latest_campaign() const {
  Stmt s(db_, "SELECT max(campaign_id) FROM campaigns");
  if (!s.step() || s.null(0)) return std::nullopt;
  return s.i64(0);
}

std::uint64_t Store::campaign_count() const {
  Stmt s(db_, "SELECT count(*) FROM campaigns");
  s.step();
  return static_cast<std::uint64_t>(s.i64(0));
}

std::optional<std::int64_t> Store::latest_unfinished_campaign() const {
  // Also one marked finished with jobs neither done nor failed (completion_problems: a store
  // written before issue 26 could be marked finished with results lost).
  Stmt s(db_,
         "SELECT max(campaign_id) FROM campaigns AS c WHERE finished_at IS NULL OR EXISTS (SELECT 1 FROM jobs AS j "
         "WHERE j.campaign_id = c.campaign_id AND j.state NOT IN ('done', 'failed'))");
  if (!s.step() || s.null(0)) return std::nullopt;
  return s.i64(0);
}

std::string local_host_name() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) return "host";
  return host;
}

bool CoordinatorLock::live() const {
  const bool gone_here = host == local_host_name() && kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
  return !gone_here && heartbeat_age_s < kCoordinatorLockStaleS;
}

std::string Store::acquire_coordinator(std::int64_t id, const std::string& host, std::int64_t pid) {
  if (mode_ == Mode::read_only) throw StoreError(path_ + ": opened read-only");
  const std::string token = random_token();
  in_transaction([&] {
    if (const auto held = coordinator_lock(id); held && held->live()) {
      std::ostringstream m;
      m << path_ << ": campaign " << id << " is being coordinated by " << held->host << " pid " << held->pid
        << " (heard from " << std::fixed << std::setprecision(1) << std::max(0.0, held->heartbeat_age_s)
        << " s ago): stop that coordinator first, or wait " << kCoordinatorLockStaleS << " s if it is gone";
      throw StoreError(m.str());
    }
    Stmt put(db_, "INSERT OR REPLACE INTO coordinator_locks (campaign_id, host, pid, token, heartbeat_at) VALUES (?, ?, ?, ?, ?)");
    put.bind(1, id).bind(2, host).bind(3, pid).bind(4, token).bind(5, unix_now());
    put.run();
  });
  return token;
}

void Store::heartbeat_coordinator(std::int64_t id, const std::string& token) {
  Stmt s(db_, "UPDATE coordinator_locks SET heartbeat_at = ? WHERE campaign_id = ? AND token = ?");
  s.bind(1, unix_now()).bind(2, id).bind(3, token);
  s.run();
  if (sqlite3_changes(db_) == 0)
    throw StoreError(path_ + ": campaign " + std::to_string(id) +
                     ": another coordinator has taken it over (this one stalled past the lock's heartbeat)");
}

std::optional<CoordinatorLock> Store::coordinator_lock(std::int64_t id) const {
  Stmt s(db_, "SELECT host, pid, heartbeat_at FROM coordinator_locks WHERE campaign_id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return CoordinatorLock{s.text(0), s.i64(1), unix_now() - s.f64(2)};
}

void Store::release_coordinator(std::int64_t id, const std::string& token) noexcept {
  try {
    Stmt s(db_, "DELETE FROM coordinator_locks WHERE campaign_id = ? AND token = ?");
    s.bind(1, id).bind(2, token);
    s.run();
  } catch (...) {
    // Leaving the row costs only the next coordinator's wait for staleness.
  }
}

std::optional<std::int64_t> Store::unfinished_campaign_of(const Sweep& sweep, std::optional<CampaignPart> part) const {
  Stmt s(db_,
         "SELECT max(campaign_id) FROM campaigns WHERE finished_at IS NULL AND sweep_json = ? AND part IS ? AND parts IS ?");
  s.bind(1, sweep_to_json(sweep));
  if (part) s.bind(2, part->index).bind(3, part->count);
  if (!s.step() || s.null(0)) return std::nullopt;
  return s.i64(0);
}

CampaignInfo Store::campaign(std::int64_t id) const {
  Stmt s(db_,
         "SELECT name, token, sweep_json, job_count, finished_at IS NOT NULL, duplicates, rejected, created_at, "
         "local_workers, cafarm_version, part, parts FROM campaigns WHERE campaign_id = ?");
  s.bind(1, id);
  if (!s.step()) throw StoreError(path_ + ": no campaign " + std::to_string(id));
  CampaignInfo c;
  c.id = id;
  c.name = s.text(0);
  c.token = s.text(1);
  c.sweep_json = s.text(2);
  c.job_count = static_cast<std::uint64_t>(s.i64(3));
  c.finished = s.i64(4) != 0;
  c.duplicates = static_cast<std::uint64_t>(s.i64(5));
  c.rejected = static_cast<std::uint64_t>(s.i64(6));
  c.created_at = s.text(7);
  if (!s.null(8)) c.local_workers = static_cast<int>(s.i64(8));
  if (!s.null(9)) c.cafarm_version = s.text(9);
  try {
    c.sweep = sweep_from_json(c.sweep_json);
  } catch (const std::exception& e) {
    throw StoreError(path_ + ": campaign " + std::to_string(id) + " has an unreadable sweep: " + e.what());
  }
  if (c.sweep.job_count() != c.job_count)
    throw StoreError(path_ + ": campaign " + std::to_string(id) + ": job count does not match its sweep");
  if (!s.null(10) || !s.null(11)) {
    const std::int64_t index = s.i64(10), count = s.i64(11);
    const CampaignPart part{static_cast<std::uint64_t>(std::max<std::int64_t>(0, index)),
                            static_cast<std::uint64_t>(std::max<std::int64_t>(0, count))};
    if (s.null(10) || s.null(11) || !part.valid_for(c.sweep.encounter_count))
      throw StoreError(path_ + ": campaign " + std::to_string(id) + ": part " + s.text(10) + "/" + s.text(11) +
                       " is not one of its sweep (allowed K/N with 1 <= K <= N <= " +
                       std::to_string(c.sweep.encounter_count) + ")");
    c.part = part;
  }
  return c;
}

std::vector<JobState> Store::job_states(std::int64_t id) const {
  const CampaignInfo c = campaign(id);
  std::vector<JobState> states(c.job_count, c.part ? JobState::outside : JobState::pending);
  Stmt s(db_, "SELECT job, state FROM jobs WHERE campaign_id = ?");
  s.bind(1, id);
  std::uint64_t rows = 0;
  while (s.step()) {
    const auto job = static_cast<std::uint64_t>(s.i64(0));
    if (!c.holds_job(job))
      throw StoreError(path_ + ": job " + std::to_string(job) + " is out of range" +
                       (c.part ? " of part " + c.part->text() : std::string()));
    states[job] = state_from(s.text(1));
    ++rows;
  }
  if (rows != c.jobs_held())
    throw StoreError(path_ + ": campaign " + std::to_string(id) + " has " + std::to_string(rows) + " jobs, expected " +
                     std::to_string(c.jobs_held()));
  return states;
}

void Store::reset_leases(std::int64_t id) {
  Stmt s(db_, "UPDATE jobs SET state = 'pending' WHERE campaign_id = ? AND state = 'leased'");
  s.bind(1, id);
  s.run();
}

std::uint64_t Store::retry_failed(std::int64_t id) {
  if (mode_ == Mode::read_only) throw StoreError(path_ + ": opened read-only");
  std::uint64_t removed = 0;
  in_transaction([&] {
    // The failed results leave their groups' totals (results, sum_elapsed_s; schema_v4.sql).
    Stmt untotal(db_,
                 "UPDATE result_totals SET results = result_totals.results - f.results, "
                 "sum_elapsed_s = result_totals.sum_elapsed_s - f.sum_elapsed_s FROM "
                 "(SELECT j.condition_id, j.logic_id, count(*) AS results, sum(r.elapsed_s) AS sum_elapsed_s "
                 "FROM results AS r JOIN jobs AS j ON j.campaign_id = r.campaign_id AND j.job = r.job "
                 "WHERE r.campaign_id = ?1 AND r.error IS NOT NULL GROUP BY j.condition_id, j.logic_id) AS f "
                 "WHERE result_totals.campaign_id = ?1 AND result_totals.condition_id = f.condition_id "
                 "AND result_totals.logic_id = f.logic_id");
    untotal.bind(1, id);
    untotal.run();
    Stmt drop(db_, "DELETE FROM results WHERE campaign_id = ? AND error IS NOT NULL");
    drop.bind(1, id);
    drop.run();
    removed = static_cast<std::uint64_t>(sqlite3_changes(db_));
    Stmt pend(db_, "UPDATE jobs SET state = 'pending' WHERE campaign_id = ? AND state = 'failed'");
    pend.bind(1, id);
    pend.run();
    if (removed > 0) {
      Stmt reopen(db_, "UPDATE campaigns SET finished_at = NULL WHERE campaign_id = ?");
      reopen.bind(1, id);
      reopen.run();
    }
  });
  return removed;
}

std::uint64_t Store::write(std::int64_t id, const WriteBatch& batch) {
  if (batch.empty()) return 0;
  const double now = unix_now();
  std::uint64_t duplicates = 0;
  // A job handed out and answered within this one batch (cheap jobs, the
  // usual case at thousands a second) has its row updated once, done with the
  // hand-out counted, instead of leased and then done: the row ends the same.
  // Only a job handed out once, not taken back, answered once in the batch.
  struct Uses {
    const Assignment* handout = nullptr;
    int handouts = 0, answers = 0;
    bool taken_back = false;
  };
  std::unordered_map<std::uint64_t, Uses> uses;
  for (const Assignment& a : batch.assignments) {
    Uses& u = uses[a.job];
    u.handout = &a;
    ++u.handouts;
  }
  for (std::uint64_t job : batch.requeued) uses[job].taken_back = true;
  for (const StoredResult& r : batch.results)
    if (auto it = uses.find(r.job); it != uses.end()) ++it->second.answers;
  std::unordered_map<std::uint64_t, const Assignment*> folded;  // job -> its hand-out
  for (const auto& [job, u] : uses)
    if (u.handouts == 1 && u.answers == 1 && !u.taken_back) folded.emplace(job, u.handout);
  in_transaction([&] {
    Stmt lease(db_,
               "UPDATE jobs SET state = 'leased', worker_id = ?, attempts = attempts + 1, leased_at = ? "
               "WHERE campaign_id = ? AND job = ? AND state IN ('pending', 'leased')");
    for (const Assignment& a : batch.assignments) {
      if (folded.count(a.job) > 0) continue;
      lease.bind(1, a.worker_id).bind(2, now).bind(3, id).bind(4, a.job);
      lease.run();
    }
    if (!batch.requeued.empty()) {
      Stmt s(db_, "UPDATE jobs SET state = 'pending' WHERE campaign_id = ? AND job = ? AND state = 'leased'");
      for (std::uint64_t job : batch.requeued) {
        s.bind(1, id).bind(2, job);
        s.run();
      }
    }
    if (!batch.results.empty()) {
      // Columns 1-6, then the typed result columns (result_columns(), for_each_result_field's order).
      static const std::string insert_sql = [] {
        std::string values = "?, ?, ?, ?, ?, ?";
        JobResult r;
        for_each_result_field(r, [&](const char*, const auto&) { values += ", ?"; });
        // Only a second result of a job is ignored (a duplicate): a value a column refuses (a NaN
        // for NOT NULL, issue 26) fails the write loudly instead of passing for a duplicate.
        return "INSERT INTO results (campaign_id, job, worker_id, elapsed_s, finished_at, error, " + result_columns() +
               ") VALUES (" + values + ") ON CONFLICT (campaign_id, job) DO NOTHING";
      }();
      Stmt ins(db_, insert_sql.c_str());
      // A result's group for the totals, from its job number (JobNumbering).
      // Not read back from the job row: UPDATE .. RETURNING builds a temporary
      // table per statement, a third of the statement's cost.
      Stmt shape(db_,
                 "SELECT encounter_count, (SELECT count(*) FROM logics WHERE campaign_id = ?1) FROM campaigns "
                 "WHERE campaign_id = ?1");
      shape.bind(1, id);
      if (!shape.step()) throw StoreError(path_ + ": no campaign " + std::to_string(id));
      const JobNumbering numbering{static_cast<std::uint64_t>(std::max<std::int64_t>(1, shape.i64(1))),
                                   static_cast<std::uint64_t>(std::max<std::int64_t>(1, shape.i64(0)))};
      Stmt done(db_, "UPDATE jobs SET state = ?, worker_id = ? WHERE campaign_id = ? AND job = ?");
      Stmt leased_and_done(db_,
                           "UPDATE jobs SET state = ?, worker_id = ?, attempts = attempts + 1, leased_at = ? "
                           "WHERE campaign_id = ? AND job = ?");
      TotalsAdder totals(db_, id);
      for (const StoredResult& r : batch.results) {
        ins.bind(1, id).bind(2, r.job).bind(3, r.worker_id).bind(4, r.elapsed_s).bind(5, now);
        if (r.ok) {
          ins.bind_null(6);
          int column = 7;
          for_each_result_value(r.result, [&](const char*, const auto& value, bool has_value) {
            if (!has_value)
              ins.bind_null(column++);  // schema_v9.sql: NULL where the run has no value
            else if constexpr (std::is_same_v<std::decay_t<decltype(value)>, Outcome>)
              ins.bind(column++, std::string(outcome_name(value)));
            else
              ins.bind(column++, value);
          });
        } else {
          ins.bind(6, r.error);
        }
        ins.run();
        const auto fold = folded.find(r.job);
        if (sqlite3_changes(db_) == 0) {
          ++duplicates;
          if (fold != folded.end()) {  // not answered after all: its hand-out as written unfolded
            lease.bind(1, fold->second->worker_id).bind(2, now).bind(3, id).bind(4, r.job);
            lease.run();
          }
          continue;
        }
        if (fold != folded.end()) {
          leased_and_done.bind(1, std::string(r.ok ? "done" : "failed")).bind(2, r.worker_id).bind(3, now);
          leased_and_done.bind(4, id).bind(5, r.job);
          leased_and_done.run();
        } else {
          done.bind(1, std::string(r.ok ? "done" : "failed")).bind(2, r.worker_id).bind(3, id).bind(4, r.job);
          done.run();
        }
        // A result without a job row is in no group, as in the views of version 3.
        if (sqlite3_changes(db_) > 0) {
          totals.add({static_cast<std::int64_t>(numbering.condition(r.job)), static_cast<std::int64_t>(numbering.logic(r.job))},
                     r);
        }
      }
      totals.flush();
    }
    if (!batch.workers.empty()) {
      Stmt s(db_,
             "INSERT INTO workers (worker_id, host, pid, state, first_seen, last_seen, jobs_done, jobs_failed, busy_s) "
             "VALUES (?1, ?2, ?3, ?4, ?5, ?5, ?6, ?7, ?8) ON CONFLICT (worker_id) DO UPDATE SET "
             "host = coalesce(nullif(excluded.host, ''), host), pid = CASE WHEN excluded.pid > 0 THEN excluded.pid ELSE pid END, "
             "state = excluded.state, last_seen = excluded.last_seen, "
             "jobs_done = max(jobs_done, excluded.jobs_done), jobs_failed = max(jobs_failed, excluded.jobs_failed), "
             "busy_s = max(busy_s, excluded.busy_s)");
      for (const WorkerRow& w : batch.workers) {
        s.bind(1, w.worker_id).bind(2, w.host).bind(3, w.pid).bind(4, w.state).bind(5, now);
        s.bind(6, w.jobs_done).bind(7, w.jobs_failed).bind(8, w.busy_s);
        s.run();
      }
    }
    const std::uint64_t all_duplicates = duplicates + batch.duplicates;
    if (all_duplicates > 0 || batch.rejected > 0) {
      Stmt s(db_, "UPDATE campaigns SET duplicates = duplicates + ?, rejected = rejected + ? WHERE campaign_id = ?");
      s.bind(1, all_duplicates).bind(2, batch.rejected).bind(3, id);
      s.run();
    }
  });
  return duplicates;
}

struct BackgroundCheckpoints::Impl {
  sqlite3* writer = nullptr;  // the store's connection, whose commits are hooked
  sqlite3* db = nullptr;      // this object's own connection
  std::string path;
  int max_wal_pages = 0;
  mutable std::mutex mutex;
  std::condition_variable changed;
  bool stopping = false;
  std::uint64_t committed = 0, checkpointed = 0;  // commits seen; commits a finished checkpoint covers
  std::string error;
  std::thread thread;

  void checkpoint() {
    const int rc = sqlite3_wal_checkpoint_v2(db, nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
    // BUSY: another connection checkpoints at this moment; the next commit wakes this one again.
    if (rc == SQLITE_OK || rc == SQLITE_BUSY) return;
    std::lock_guard<std::mutex> lock(mutex);
    if (error.empty()) error = path + ": checkpoint failed: " + sqlite3_errmsg(db);
  }
  // sqlite3_wal_hook: after each commit of `writer`, its write lock released.
  static int on_commit(void* self, sqlite3*, const char*, int wal_pages) {
    auto* impl = static_cast<Impl*>(self);
    std::unique_lock<std::mutex> lock(impl->mutex);
    const std::uint64_t commit = ++impl->committed;
    impl->changed.notify_all();
    if (wal_pages > impl->max_wal_pages)
      impl->changed.wait(lock, [&] { return impl->stopping || impl->checkpointed >= commit; });
    return SQLITE_OK;
  }
  void run() {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return stopping || committed > checkpointed; });
      if (stopping) return;
      const std::uint64_t covered = committed;
      lock.unlock();
      checkpoint();
      lock.lock();
      checkpointed = covered;
      changed.notify_all();
    }
  }
};

BackgroundCheckpoints::BackgroundCheckpoints(Store& store, std::int64_t max_wal_bytes) : impl_(std::make_unique<Impl>()) {
  impl_->writer = store.db_;
  impl_->path = store.path();
  {
    // The hook counts pages, whose size is the store's (kPageSizeBytes for a new one).
    Stmt page(store.db_, "PRAGMA page_size");
    page.step();
    impl_->max_wal_pages = static_cast<int>(std::max<std::int64_t>(1, max_wal_bytes / std::max<std::int64_t>(512, page.i64(0))));
  }
  if (sqlite3_open_v2(impl_->path.c_str(), &impl_->db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    const std::string message = impl_->db != nullptr ? sqlite3_errmsg(impl_->db) : "out of memory";
    sqlite3_close(impl_->db);
    throw StoreError(impl_->path + ": cannot open for checkpoints: " + message);
  }
  // A new connection learns that the file is in WAL mode on its first read;
  // before it, a checkpoint through it does nothing.
  std::string journal;
  try {
    Stmt mode(impl_->db, "PRAGMA journal_mode");
    if (mode.step()) journal = mode.text(0);
  } catch (const StoreError&) {  // reported as the journal mode it could not read
  }
  if (journal != "wal") {
    sqlite3_close(impl_->db);
    throw StoreError(impl_->path + ": background checkpoints need a WAL store, its journal mode is '" + journal + "'");
  }
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
  // Replaces the automatic checkpoint (itself a WAL hook) on the store's connection.
  sqlite3_wal_hook(impl_->writer, &Impl::on_commit, impl_.get());
}

BackgroundCheckpoints::~BackgroundCheckpoints() {
  sqlite3_wal_autocheckpoint(impl_->writer, 1000);  // SQLite's default again (removes the hook)
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->changed.notify_all();
  impl_->thread.join();
  impl_->checkpoint();
  sqlite3_close(impl_->db);
}

std::string BackgroundCheckpoints::error() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->error;
}

std::vector<std::string> Store::completion_problems(std::int64_t id) const {
  std::vector<std::string> out;
  count_rows(db_, id, out, "SELECT count(*), min(job) FROM jobs WHERE campaign_id = ? AND state NOT IN ('done', 'failed')",
             "job(s) neither done nor failed");
  count_rows(db_, id, out, kRecordedWithoutResultSql, kRecordedWithoutResult);
  count_rows(db_, id, out,
             "SELECT count(*), min(j.job) FROM jobs j JOIN results r ON r.campaign_id = j.campaign_id AND r.job = j.job "
             "WHERE j.campaign_id = ? AND j.state = 'failed' AND coalesce(r.error, '') = ''",
             "failed job(s) without a reason");
  return out;
}

void Store::mark_finished(std::int64_t id) {
  Stmt s(db_,
         "UPDATE campaigns SET finished_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') "
         "WHERE campaign_id = ? AND finished_at IS NULL");
  s.bind(1, id);
  s.run();
}

Progress Store::progress(std::int64_t id) const {
  const CampaignInfo c = campaign(id);
  Progress p;
  p.total = c.jobs_held();
  p.duplicates = c.duplicates;
  p.rejected = c.rejected;
  Stmt s(db_, "SELECT state, count(*) FROM jobs WHERE campaign_id = ? GROUP BY state");
  s.bind(1, id);
  while (s.step()) {
    const auto n = static_cast<std::uint64_t>(s.i64(1));
    switch (state_from(s.text(0))) {
      case JobState::pending: p.pending = n; break;
      case JobState::leased: p.leased = n; break;
      case JobState::done: p.done = n; break;
      case JobState::failed: p.failed = n; break;
      case JobState::outside: break;  // never a stored state
    }
  }
  // From the totals (schema_v4.sql), not a scan of the results.
  Stmt m(db_, "SELECT coalesce(sum(sum_elapsed_s) / nullif(sum(results), 0), 0) FROM result_totals WHERE campaign_id = ?");
  m.bind(1, id);
  if (m.step()) p.mean_elapsed_s = m.f64(0);
  return p;
}

std::vector<WorkerRow> Store::workers() const {
  std::vector<WorkerRow> out;
  Stmt s(db_,
         "SELECT worker_id, host, pid, state, jobs_done, jobs_failed, busy_s, last_seen FROM workers ORDER BY last_seen DESC");
  while (s.step()) {
    WorkerRow w;
    w.worker_id = s.text(0);
    w.host = s.text(1);
    w.pid = s.i64(2);
    w.state = s.text(3);
    w.jobs_done = static_cast<std::uint64_t>(s.i64(4));
    w.jobs_failed = static_cast<std::uint64_t>(s.i64(5));
    w.busy_s = s.f64(6);
    w.last_seen = s.f64(7);
    out.push_back(std::move(w));
  }
  return out;
}

std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> Store::results_by_worker(std::int64_t id) const {
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> out;
  Stmt s(db_,
         "SELECT worker_id, sum(error IS NULL), sum(error IS NOT NULL) FROM results WHERE campaign_id = ? "
         "GROUP BY worker_id");
  s.bind(1, id);
  while (s.step())
    out[s.text(0)] = {static_cast<std::uint64_t>(s.i64(1)), static_cast<std::uint64_t>(s.i64(2))};
  return out;
}

std::vector<FailedJob> Store::failed_jobs(std::int64_t id, std::size_t limit) const {
  const CampaignInfo c = campaign(id);
  std::vector<FailedJob> out;
  Stmt s(db_, "SELECT job, worker_id, error FROM results WHERE campaign_id = ? AND error IS NOT NULL ORDER BY job LIMIT ?");
  s.bind(1, id).bind(2, static_cast<std::int64_t>(limit));
  while (s.step()) {
    FailedJob f;
    f.job = static_cast<std::uint64_t>(s.i64(0));
    f.worker_id = s.text(1);
    f.error = s.text(2);
    if (f.job < c.job_count) f.spec_json = nlohmann::json(c.sweep.job(f.job)).dump();
    out.push_back(std::move(f));
  }
  return out;
}

namespace {

// Copies the rows `select` gives (one campaign's, from another store) into
// `table` of `to`, every column as it is (type and bits) except campaign_id,
// which becomes `campaign`. `conflict`: the statement's ON CONFLICT clause, if any.
void copy_rows(Stmt& select, sqlite3* to, const std::string& table, std::int64_t campaign,
               const std::string& conflict = "") {
  Stmt* insert = nullptr;
  std::unique_ptr<Stmt> made;
  int campaign_column = -1;
  while (select.step()) {
    if (insert == nullptr) {
      std::string names, values;
      for (int c = 0; c < select.columns(); ++c) {
        const std::string name = select.column_name(c);
        if (name == "campaign_id") campaign_column = c;
        names += (c > 0 ? ", \"" : "\"") + name + "\"";
        values += c > 0 ? ", ?" : "?";
      }
      made = std::make_unique<Stmt>(to, ("INSERT INTO " + table + " (" + names + ") VALUES (" + values + ") " + conflict).c_str());
      insert = made.get();
    }
    for (int c = 0; c < select.columns(); ++c) {
      if (c == campaign_column)
        insert->bind(c + 1, campaign);
      else
        insert->bind_column(c + 1, select, c);
    }
    insert->run();
  }
}

}  // namespace

std::pair<std::string, std::optional<std::int64_t>> parse_part_store(const std::string& entry) {
  // A file by that name wins, so a path that itself ends in ":<digits>" still works.
  if (std::filesystem::exists(entry)) return {entry, std::nullopt};
  const std::size_t colon = entry.rfind(':');
  if (colon != std::string::npos && colon > 0 && colon + 1 < entry.size() && entry.size() - colon <= 19 &&
      std::all_of(entry.begin() + static_cast<std::ptrdiff_t>(colon) + 1, entry.end(),
                  [](char ch) { return ch >= '0' && ch <= '9'; })) {
    const std::string path = entry.substr(0, colon);
    if (std::filesystem::exists(path)) return {path, std::stoll(entry.substr(colon + 1))};
  }
  throw StoreError(entry + ": no such store (give a file, or FILE:ID for one campaign of it)");
}

MergeSummary Store::merge_parts(const std::vector<std::string>& part_paths, const EncounterSampler& sampler) {
  if (mode_ == Mode::read_only) throw StoreError(path_ + ": opened read-only");
  if (part_paths.empty()) throw StoreError("merge: no part store given");
  struct Part {
    std::string path;
    const Store* store;
    CampaignInfo campaign;
  };
  std::vector<std::unique_ptr<Store>> stores;  // open read-only until the merge is written
  std::vector<Part> parts;
  for (const std::string& entry : part_paths) {
    const auto [path, only] = parse_part_store(entry);
    std::error_code ec;
    if (std::filesystem::equivalent(path, path_, ec))
      throw StoreError(path + ": is the store merged into (--db); give the parts' stores only");
    const Store* store = stores.emplace_back(std::make_unique<Store>(path, Mode::read_only)).get();
    std::vector<std::int64_t> ids;
    {
      Stmt s(store->db_, "SELECT campaign_id FROM campaigns WHERE part IS NOT NULL ORDER BY campaign_id");
      while (s.step()) ids.push_back(s.i64(0));
    }
    if (ids.empty()) throw StoreError(path + ": holds no campaign part (made by `cafarm run --part K/N`)");
    if (only) {
      if (std::find(ids.begin(), ids.end(), *only) == ids.end()) {
        std::string held;
        for (const std::int64_t id : ids) held += (held.empty() ? "" : ", ") + std::to_string(id);
        throw StoreError(entry + ": campaign " + std::to_string(*only) + " is not a campaign part of " + path +
                         " (its parts are campaigns " + held + ")");
      }
      ids = {*only};
    }
    for (const std::int64_t part_id : ids) {
      CampaignInfo c = store->campaign(part_id);
      const std::string where = path + " campaign " + std::to_string(c.id) + " (part " + c.part->text() + ")";
      if (const auto lock = store->coordinator_lock(c.id); lock && lock->live())
        throw StoreError(where + ": is being coordinated (host " + lock->host + ", pid " + std::to_string(lock->pid) +
                         "): merge it once its coordinator has stopped");
      if (const auto problems = store->inconsistencies(c.id); !problems.empty())
        throw StoreError(where + ": inconsistent: " + problems.front());
      parts.push_back(Part{path, store, std::move(c)});
    }
  }
  // One sweep, one N, one cafarm, each part once.
  const CampaignInfo& first = parts.front().campaign;
  auto where = [](const Part& p) { return p.path + " campaign " + std::to_string(p.campaign.id); };
  std::map<std::uint64_t, const Part*> by_index;
  for (const Part& p : parts) {
    const CampaignInfo& c = p.campaign;
    if (c.sweep_json != first.sweep_json)
      throw StoreError(where(p) + " ('" + c.name + "'): its sweep (sweep_json) differs from that of " +
                       where(parts.front()) + " ('" + first.name + "'): merge the parts of one sweep");
    if (c.part->count != first.part->count)
      throw StoreError(where(p) + ": part " + c.part->text() + " is not of the same split as " + where(parts.front()) +
                       "'s part " + first.part->text() + " (parts N)");
    if (c.cafarm_version != first.cafarm_version)
      throw StoreError(where(p) + ": made by cafarm " + c.cafarm_version + ", " + where(parts.front()) + " by " +
                       first.cafarm_version + " (cafarm_version): results of two versions are not one campaign");
    if (const auto [it, fresh] = by_index.emplace(c.part->index, &p); !fresh)
      throw StoreError("part " + c.part->text() + " is in both " + where(*it->second) + " and " + where(p) +
                       ": give the one to merge as FILE:ID");
  }

  MergeSummary summary;
  summary.name = first.name;
  summary.parts_count = first.part->count;
  in_transaction([&] {
    const std::int64_t id = insert_campaign(first.sweep, sampler, std::nullopt, std::nullopt, /*job_rows=*/false);
    summary.campaign_id = id;
    std::uint64_t duplicates = 0, rejected = 0;
    for (const auto& [index, part] : by_index) {
      sqlite3* from = part->store->db_;
      const std::int64_t part_id = part->campaign.id;
      // A leased job's lease ended with its coordinator: pending, as a restarted coordinator makes it.
      Stmt jobs(from,
                "SELECT campaign_id, job, encounter_index, condition_id, logic_id, "
                "CASE state WHEN 'leased' THEN 'pending' ELSE state END AS state, worker_id, attempts, leased_at "
                "FROM jobs WHERE campaign_id = ? ORDER BY job");
      jobs.bind(1, part_id);
      copy_rows(jobs, db_, "jobs", id);
      Stmt results(from, "SELECT * FROM results WHERE campaign_id = ? ORDER BY job");
      results.bind(1, part_id);
      copy_rows(results, db_, "results", id);
      // The workers that ran a job of the part (the workers table is the
      // file's, not a campaign's: another campaign's workers stay out). A
      // worker seen by several parts keeps its latest row (its counts are its
      // process's, not a part's).
      Stmt workers(from,
                   "SELECT * FROM workers WHERE worker_id IN (SELECT worker_id FROM results WHERE campaign_id = ?1 "
                   "UNION SELECT worker_id FROM jobs WHERE campaign_id = ?1 AND worker_id IS NOT NULL)");
      workers.bind(1, part_id);
      copy_rows(workers, db_, "workers", id,
                "ON CONFLICT (worker_id) DO UPDATE SET host = excluded.host, pid = excluded.pid, state = excluded.state, "
                "first_seen = min(first_seen, excluded.first_seen), last_seen = excluded.last_seen, "
                "jobs_done = excluded.jobs_done, jobs_failed = excluded.jobs_failed, busy_s = excluded.busy_s "
                "WHERE excluded.last_seen > workers.last_seen");
      duplicates += part->campaign.duplicates;
      rejected += part->campaign.rejected;
      summary.merged.push_back(part->campaign.part->text() + " from " + where(*part));
    }
    // The totals from the merged results (schema_v4.sql's upgrade, for this campaign).
    Stmt totals(db_,
                "UPDATE result_totals SET results = s.results, sum_elapsed_s = s.sum_elapsed_s, n = s.n, cr = s.cr, "
                "cd = s.cd, fa = s.fa, md = s.md, \"in\" = s.\"in\", la = s.la, "
                "secondary_conflicts = s.secondary_conflicts, clear_of_conflict = s.clear_of_conflict, "
                "sum_feedback_availability = s.sum_feedback_availability, sum_feedback_error = s.sum_feedback_error "
                "FROM (SELECT * FROM result_totals_from_results WHERE campaign_id = ?1) AS s "
                "WHERE result_totals.campaign_id = ?1 AND result_totals.condition_id = s.condition_id "
                "AND result_totals.logic_id = s.logic_id");
    totals.bind(1, id);
    totals.run();
    Stmt emergency(db_,
                   "UPDATE emergency_totals SET n = s.n, nmac = s.nmac "
                   "FROM (SELECT * FROM emergency_totals_from_results WHERE campaign_id = ?1) AS s "
                   "WHERE emergency_totals.campaign_id = ?1 AND emergency_totals.condition_id = s.condition_id "
                   "AND emergency_totals.logic_id = s.logic_id AND emergency_totals.emergency_id = s.emergency_id");
    emergency.bind(1, id);
    emergency.run();
    // The parts' cafarm made the results: the merged campaign says so.
    Stmt c(db_, "UPDATE campaigns SET duplicates = ?, rejected = ?, cafarm_version = ? WHERE campaign_id = ?");
    c.bind(1, duplicates).bind(2, rejected);
    if (first.cafarm_version.empty())
      c.bind_null(3);
    else
      c.bind(3, first.cafarm_version);
    c.bind(4, id);
    c.run();
    // The parts no input holds: their jobs pending.
    const std::uint64_t encounters = first.sweep.encounter_count;
    for (std::uint64_t k = 1; k <= first.part->count; ++k) {
      if (by_index.count(k) > 0) continue;
      summary.missing.push_back(k);
      const CampaignPart missing{k, first.part->count};
      insert_job_rows(id, first.sweep, missing.first_encounter(encounters), missing.end_encounter(encounters));
    }
    const Progress p = progress(id);
    summary.jobs = p.total;
    summary.recorded = p.done + p.failed;
    // Each part passed inconsistencies() and its rows are copied as they are:
    // what is left to check is that they add up (the full check would read
    // every result once more: 9 s at 10^6 results).
    Stmt results(db_, "SELECT count(*) FROM results WHERE campaign_id = ?");
    results.bind(1, id);
    results.step();
    if (p.done + p.failed + p.pending + p.leased != first.job_count || p.leased != 0 ||
        static_cast<std::uint64_t>(results.i64(0)) != summary.recorded)
      throw StoreError(path_ + ": the merged campaign would be inconsistent (" + std::to_string(results.i64(0)) +
                       " results for " + std::to_string(summary.recorded) + " recorded jobs, " +
                       std::to_string(p.done + p.failed + p.pending + p.leased) + " job rows for " +
                       std::to_string(first.job_count) + " jobs); nothing was written");
    if (summary.recorded == summary.jobs) mark_finished(id);
  });
  return summary;
}

DigestLabels Store::digest_labels(std::int64_t id) const {
  // From the rows the views and the report label their figures with, not
  // from the stored sweep (inconsistencies() holds the two together).
  DigestLabels labels;
  Stmt c(db_, "SELECT seed, encounter_count, step_s FROM campaigns WHERE campaign_id = ?");
  c.bind(1, id);
  if (!c.step()) throw StoreError(path_ + ": no campaign " + std::to_string(id));
  labels.seed = static_cast<std::uint64_t>(c.i64(0));
  labels.encounter_count = static_cast<std::uint64_t>(c.i64(1));
  labels.step_s = c.f64(2);
  auto json_or_null = [&](const Stmt& row, int column, const char* what) {
    if (row.null(column)) return nlohmann::json();
    try {
      return nlohmann::json::parse(row.text(column));
    } catch (const nlohmann::json::exception& e) {
      throw StoreError(path_ + ": campaign " + std::to_string(id) + ": " + what + " does not parse: " + e.what());
    }
  };
  Stmt cond(db_,
            "SELECT name, field_of_regard, noise, noise_level, roll_stabilised_for, intruder_disturbance, "
            "parameters_json FROM conditions WHERE campaign_id = ? ORDER BY condition_id");
  cond.bind(1, id);
  while (cond.step())
    labels.conditions.push_back({cond.text(0), cond.i64(1) != 0, cond.i64(2) != 0, cond.f64(3), cond.i64(4) != 0,
                                 cond.i64(5) != 0, json_or_null(cond, 6, "conditions.parameters_json")});
  Stmt logic(db_, "SELECT name, kind, parameters_json FROM logics WHERE campaign_id = ? ORDER BY logic_id");
  logic.bind(1, id);
  while (logic.step())
    labels.logics.push_back(DigestLabels::logic(logic.text(0), logic.null(1) ? nlohmann::json() : nlohmann::json(logic.text(1)),
                                                json_or_null(logic, 2, "logics.parameters_json")));
  return labels;
}

std::string Store::digest(std::int64_t id) const {
  ResultsDigest digest(digest_labels(id));
  Stmt s(db_, ("SELECT job, error, " + result_columns() + " FROM results WHERE campaign_id = ? ORDER BY job").c_str());
  s.bind(1, id);
  while (s.step()) {
    const auto job = static_cast<std::uint64_t>(s.i64(0));
    if (s.null(1))
      digest.add(job, result_from_row(s, 2));
    else
      digest.add(job, "error: " + s.text(1));
  }
  return digest.hex();
}

std::vector<std::string> Store::inconsistencies(std::int64_t id) const {
  const CampaignInfo c = campaign(id);
  std::vector<std::string> out;
  // Each check: how many rows and the first job, in one statement.
  auto check = [&](const char* sql, const std::string& what) { count_rows(db_, id, out, sql, what); };
  {
    Stmt n(db_, "SELECT count(*) FROM jobs WHERE campaign_id = ?");
    n.bind(1, id);
    n.step();
    if (static_cast<std::uint64_t>(n.i64(0)) != c.jobs_held())
      out.push_back("the job table has " + std::to_string(n.i64(0)) + " rows for " + std::to_string(c.jobs_held()) +
                    " jobs" + (c.part ? " of part " + c.part->text() : std::string()));
    // Rows of jobs the campaign does not hold: numbers past the sweep, or another part's encounters.
    const CampaignPart whole;
    Stmt outside(db_,
                 "SELECT count(*), min(job) FROM jobs WHERE campaign_id = ? AND (job < 0 OR job >= ? OR "
                 "encounter_index <> job % ? OR encounter_index < ? OR encounter_index >= ?)");
    const std::uint64_t encounters = c.sweep.encounter_count;
    outside.bind(1, id).bind(2, c.job_count).bind(3, encounters);
    outside.bind(4, c.part.value_or(whole).first_encounter(encounters));
    outside.bind(5, c.part.value_or(whole).end_encounter(encounters));
    if (outside.step() && outside.i64(0) > 0)
      out.push_back(std::to_string(outside.i64(0)) + " job row(s) not of the campaign" +
                    (c.part ? " part " + c.part->text() : std::string()) + " (first: job " +
                    std::to_string(outside.i64(1)) + ")");
  }
  // The labels the report and the digest read (the campaign's, conditions'
  // and logics' rows) against the stored sweep, which resume makes the job
  // specs from: an edit of one of them alone is named here (issue 26, item 7).
  {
    const DigestLabels rows = digest_labels(id);
    const Sweep& sweep = c.sweep;
    auto quoted = [](const std::string& name) {
      std::string q(1, '\'');  // appended, not `"'" + ...`: GCC 12's -Wrestrict false positive (bug 105329)
      q += printable(name);
      q += '\'';
      return q;
    };
    if (rows.seed != sweep.seed || rows.encounter_count != sweep.encounter_count || rows.step_s != sweep.step_s)
      out.push_back("the campaign's seed, encounter count or step disagree with its stored sweep");
    if (rows.conditions.size() != sweep.conditions.size())
      out.push_back("the conditions table has " + std::to_string(rows.conditions.size()) + " rows for the " +
                    std::to_string(sweep.conditions.size()) + " conditions of the stored sweep");
    for (std::size_t k = 0; k < std::min(rows.conditions.size(), sweep.conditions.size()); ++k) {
      const DigestLabels::Condition& a = rows.conditions[k];
      const ConditionSpec& b = sweep.conditions[k];
      if (a.name != b.name || a.field_of_regard != b.field_of_regard || a.noise != b.noise ||
          a.noise_level != b.noise_level || a.roll_stabilised_for != b.roll_stabilised_for ||
          a.intruder_disturbance != b.intruder_disturbance)
        out.push_back("condition " + std::to_string(k) + " is " + quoted(a.name) + " in the conditions table and " +
                      quoted(b.name) + " in the stored sweep" + (a.name == b.name ? ", with other switches" : ""));
    }
    if (rows.logics.size() != sweep.logics.size())
      out.push_back("the logics table has " + std::to_string(rows.logics.size()) + " rows for the " +
                    std::to_string(sweep.logics.size()) + " logics of the stored sweep");
    for (std::size_t k = 0; k < std::min(rows.logics.size(), sweep.logics.size()); ++k) {
      const DigestLabels::Logic& a = rows.logics[k];
      // A shorthand resolves with this cafarm's defaults, perhaps not those it was stored with: its name alone is compared.
      bool same = a.name == sweep.logics[k].name;
      if (same && !sweep.logics[k].kind.empty()) {
        const nlohmann::json resolved = sweep.resolved_logic(k);
        const DigestLabels::Logic b = DigestLabels::logic(a.name, resolved.at("kind"), resolved.at("parameters"));
        same = a.kind == b.kind && a.parameters == b.parameters;
      }
      if (!same)
        out.push_back("logic " + std::to_string(k) + " is " + quoted(a.name) + " in the logics table and " +
                      quoted(sweep.logics[k].name) + " in the stored sweep" +
                      (a.name == sweep.logics[k].name ? ", with other parameters" : ""));
    }
  }
  check(kRecordedWithoutResultSql, kRecordedWithoutResult);
  check("SELECT count(*), min(r.job) FROM results r LEFT JOIN jobs j ON j.campaign_id = r.campaign_id AND j.job = r.job "
        "WHERE r.campaign_id = ? AND (j.job IS NULL OR (r.error IS NULL AND j.state <> 'done') "
        "OR (r.error IS NOT NULL AND j.state <> 'failed'))",
        "result(s) disagree with their job's state");
  // Table 4.1 (classify_outcome): the outcome follows from NA, A and NM.
  check("SELECT count(*), min(job) FROM results WHERE campaign_id = ? AND error IS NULL AND outcome IS NOT "
        "CASE WHEN NOT alert THEN (CASE WHEN nmac THEN 'MD' ELSE 'CR' END) "
        "WHEN nmac_unequipped THEN (CASE WHEN nmac THEN 'LA' ELSE 'CD' END) "
        "ELSE (CASE WHEN nmac THEN 'IN' ELSE 'FA' END) END",
        "result(s) whose outcome disagrees with their NMAC and alert flags");
  check("SELECT count(*), min(job) FROM results WHERE campaign_id = ? AND error IS NULL AND (conflicts < 0 "
        "OR feedback_availability < 0 OR feedback_availability > 1 OR feedback_error < 0 OR min_horizontal_m < 0 "
        "OR min_vertical_m < 0 OR (alert AND conflicts < 1) OR (NOT alert AND conflicts <> 0))",
        "result(s) with values out of their range (conflicts, feedback availability in [0, 1], separations >= 0)");
  // schema_v9.sql: NULL only where a run has no value, which an alerted run always has.
  check("SELECT count(*), min(job) FROM results WHERE campaign_id = ? AND error IS NULL AND alert AND "
        "(clear_of_conflict IS NULL OR feedback_availability IS NULL OR feedback_error IS NULL OR first_alert_s IS NULL "
        "OR first_alert_tcpa_s IS NULL OR first_alert_range_h_m IS NULL OR first_alert_range_v_m IS NULL)",
        "alerted result(s) without a first-alert, conflict or feedback value (NULL)");
  // The totals the views read (schema_v4.sql) against a new sum of the
  // results (seconds at 10^6 results: both sides are summed once): counts
  // exactly, sums to 1e-9 (relative), as a running sum depends on the order
  // the results arrived in.
  Stmt totals(db_,
              "WITH groups AS (SELECT c.condition_id, l.logic_id, c.name || ' / ' || l.name AS name "
              "  FROM conditions AS c JOIN logics AS l ON l.campaign_id = c.campaign_id WHERE c.campaign_id = ?1) "
              "SELECT g.condition_id, g.logic_id, g.name FROM groups AS g "
              "LEFT JOIN result_totals AS t ON t.campaign_id = ?1 AND t.condition_id = g.condition_id "
              "  AND t.logic_id = g.logic_id "
              "LEFT JOIN (SELECT * FROM result_totals_from_results WHERE campaign_id = ?1) AS s "
              "  ON s.condition_id = g.condition_id AND s.logic_id = g.logic_id "
              "WHERE t.campaign_id IS NULL OR t.results <> coalesce(s.results, 0) OR t.n <> coalesce(s.n, 0) "
              "  OR t.cr <> coalesce(s.cr, 0) OR t.cd <> coalesce(s.cd, 0) OR t.fa <> coalesce(s.fa, 0) "
              "  OR t.md <> coalesce(s.md, 0) OR t.\"in\" <> coalesce(s.\"in\", 0) OR t.la <> coalesce(s.la, 0) "
              "  OR t.secondary_conflicts <> coalesce(s.secondary_conflicts, 0) "
              "  OR t.clear_of_conflict <> coalesce(s.clear_of_conflict, 0) "
              "  OR abs(t.sum_elapsed_s - coalesce(s.sum_elapsed_s, 0.0)) > 1e-9 * max(1.0, abs(t.sum_elapsed_s)) "
              "  OR abs(t.sum_feedback_availability - coalesce(s.sum_feedback_availability, 0.0)) "
              "     > 1e-9 * max(1.0, abs(t.sum_feedback_availability)) "
              "  OR abs(t.sum_feedback_error - coalesce(s.sum_feedback_error, 0.0)) "
              "     > 1e-9 * max(1.0, abs(t.sum_feedback_error)) "
              "UNION "
              "SELECT g.condition_id, g.logic_id, g.name FROM groups AS g CROSS JOIN emergency_conditions AS e "
              "LEFT JOIN emergency_totals AS t ON t.campaign_id = ?1 AND t.condition_id = g.condition_id "
              "  AND t.logic_id = g.logic_id AND t.emergency_id = e.emergency_id "
              "LEFT JOIN (SELECT * FROM emergency_totals_from_results WHERE campaign_id = ?1) AS s "
              "  ON s.condition_id = g.condition_id AND s.logic_id = g.logic_id AND s.emergency_id = e.emergency_id "
              "WHERE t.campaign_id IS NULL OR t.n <> coalesce(s.n, 0) OR t.nmac <> coalesce(s.nmac, 0) "
              "ORDER BY 1, 2");
  totals.bind(1, id);
  std::uint64_t stale_groups = 0;
  std::string first_stale;
  while (totals.step()) {
    if (stale_groups++ == 0) first_stale = totals.text(2);
  }
  if (stale_groups > 0)
    out.push_back(std::to_string(stale_groups) +
                  " (condition, logic) group(s) whose totals (result_totals, emergency_totals) disagree with their "
                  "results (first: " + first_stale + ")");
  return out;
}

std::optional<StoredResult> Store::stored_result(std::int64_t id, std::uint64_t job) const {
  Stmt s(db_, ("SELECT worker_id, elapsed_s, error, " + result_columns() + " FROM results WHERE campaign_id = ? AND job = ?")
                  .c_str());
  s.bind(1, id).bind(2, static_cast<std::int64_t>(job));
  if (!s.step()) return std::nullopt;
  StoredResult r;
  r.job = job;
  r.worker_id = s.text(0);
  r.elapsed_s = s.f64(1);
  r.ok = s.null(2);
  if (r.ok) {
    r.result = result_from_row(s, 3);
  } else {
    r.error = s.text(2);
  }
  return r;
}

std::vector<nlohmann::json> Store::metrics(std::int64_t id) const {
  std::vector<nlohmann::json> rows;
  Stmt s(db_, "SELECT * FROM metrics WHERE campaign_id = ?");
  s.bind(1, id);
  const int columns = sqlite3_column_count(s.get());
  while (s.step()) {
    nlohmann::json row = nlohmann::json::object();
    for (int c = 0; c < columns; ++c) {
      const std::string name = sqlite3_column_name(s.get(), c);
      switch (sqlite3_column_type(s.get(), c)) {
        case SQLITE_INTEGER: row[name] = s.i64(c); break;
        case SQLITE_FLOAT: row[name] = s.f64(c); break;
        case SQLITE_NULL: row[name] = nullptr; break;
        default: row[name] = s.text(c); break;
      }
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

void Store::query_csv(const std::string& sql, std::ostream& out, const QueryOptions& options) const {
  if (options.significant_digits < 1 || options.significant_digits > 17)
    throw StoreError("query: significant digits " + std::to_string(options.significant_digits) + ": allowed 1 to 17");
  struct DropShadows {
    const Store& store;
    bool active;
    ~DropShadows() {
      if (!active) return;
      try {
        std::vector<std::string> views;
        {
          Stmt temp(store.db_, "SELECT name FROM temp.sqlite_master WHERE type = 'view'");
          while (temp.step()) views.push_back(temp.text(0));
        }
        for (const std::string& v : views)
          sqlite3_exec(store.db_, ("DROP VIEW temp.\"" + v + "\"").c_str(), nullptr, nullptr, nullptr);
      } catch (const StoreError&) {
        // Only this connection sees them; they go with it.
      }
    }
  } drop_shadows{*this, options.campaign.has_value()};
  if (options.campaign) {
    campaign(*options.campaign);  // throws if absent
    // Unqualified names find the temp schema first, so these views stand in
    // for main's tables and views; main's own views keep reading main's
    // tables. Dropped when the query ends (drop_shadows), so a Store can run several.
    std::vector<std::string> names;
    {
      Stmt objects(db_,
                   "SELECT m.name FROM main.sqlite_master m WHERE m.type IN ('table', 'view') AND m.name <> 'campaigns' AND "
                   "EXISTS (SELECT 1 FROM pragma_table_info(m.name) p WHERE p.name = 'campaign_id') ORDER BY m.name");
      while (objects.step()) names.push_back(objects.text(0));
    }
    for (const std::string& name : names)
      exec(("CREATE TEMP VIEW \"" + name + "\" AS SELECT * FROM main.\"" + name +
            "\" WHERE campaign_id = " + std::to_string(*options.campaign))
               .c_str());
  }
  sqlite3_stmt* raw = nullptr;
  const char* tail = nullptr;
  if (sqlite3_prepare_v2(db_, sql.c_str(), static_cast<int>(sql.size()), &raw, &tail) != SQLITE_OK)
    throw StoreError(std::string("query refused: ") + sqlite3_errmsg(db_));
  struct Finalize {
    sqlite3_stmt* s;
    ~Finalize() { sqlite3_finalize(s); }
  } guard{raw};
  if (raw == nullptr) throw StoreError("query refused: the query is empty");
  for (const char* p = tail; p != nullptr && *p != '\0'; ++p) {
    if (*p != ' ' && *p != '\n' && *p != '\t' && *p != '\r' && *p != ';')
      throw StoreError("query refused: give one statement at a time");
  }
  if (!sqlite3_stmt_readonly(raw)) throw StoreError("query refused: the statement would write; `cafarm query` is read-only");
  auto csv = [](const std::string& v) {
    if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
    std::string q = "\"";
    for (char ch : v) {
      if (ch == '"') q += '"';
      q += ch;
    }
    return q + "\"";
  };
  const int columns = sqlite3_column_count(raw);
  for (int c = 0; c < columns; ++c) out << (c ? "," : "") << csv(sqlite3_column_name(raw, c));
  out << "\n";
  for (;;) {
    const int rc = sqlite3_step(raw);
    if (rc == SQLITE_DONE) break;
    if (rc != SQLITE_ROW) throw StoreError(std::string("query failed: ") + sqlite3_errmsg(db_));
    for (int c = 0; c < columns; ++c) {
      if (c) out << ",";
      if (sqlite3_column_type(raw, c) == SQLITE_FLOAT) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.*g", options.significant_digits, sqlite3_column_double(raw, c));
        out << buf;
      } else if (sqlite3_column_type(raw, c) != SQLITE_NULL) {
        const auto* p = sqlite3_column_text(raw, c);
        out << csv(std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(raw, c)));
      }
    }
    out << "\n";
  }
}

}  // namespace cafarm::store
