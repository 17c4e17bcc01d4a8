// Opening and closing a store: the constructor (its checks of the file, the
// connection's settings), the destructor, exec, transactions, the header check,
// WAL mode and the table count.
#include "store_internal.hpp"

#include <sys/stat.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <thread>

namespace cafarm::store {

using detail::Stmt;
using detail::kLockWaitMs;

namespace {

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

}  // namespace cafarm::store
