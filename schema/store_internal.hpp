#pragma once
// The store's private helpers shared by its source files (store_*.cpp): the
// checked prepared statement Stmt, the clock, job states from their names, a
// random token, the typed result columns and the row reader, the lock waits.
// Only schema/store_*.cpp include it.
#include <sqlite3.h>

#include <cstdint>
#include <string>

#include "store.hpp"

namespace cafarm::store::detail {

// The current unix time [s].
double unix_now();

// A job state from its name in the jobs table (anything else: pending).
JobState state_from(const std::string& s);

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
const std::string& result_columns();

// The result a row's typed columns hold, read from column `first` on in
// result_columns()' order. A REAL column gives back the double it was given
// (schema_v8.sql). NULL is a field without a value (result_field_has_value,
// schema_v9.sql: JobResult's default, which the canonical text writes as it
// always did) or else what SQLite keeps of a NaN. `alert` comes before the
// fields that can lack a value.
JobResult result_from_row(const Stmt& row, int first);

// 16 random hexadecimal digits (a campaign's or a coordinator lock's token).
std::string random_token();

// How long a statement waits for another connection's lock [ms]; creating a
// campaign waits longer (create_campaign).
constexpr int kLockWaitMs = 10'000;
constexpr int kCreateLockWaitMs = 120'000;

}  // namespace cafarm::store::detail
