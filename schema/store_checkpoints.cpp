// BackgroundCheckpoints: a store's WAL checkpoints on a thread and a connection
// of their own (issue 14, item 3).
#include "store_internal.hpp"

#include <algorithm>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

namespace cafarm::store {

using detail::Stmt;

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

}  // namespace cafarm::store
