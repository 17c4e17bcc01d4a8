#pragma once
// The coordinator's store writes on a thread of their own (issue 14, item 3):
// the main loop hands each WriteBatch over and goes on taking results and
// handing out jobs while SQLite commits the batch before. Batches are written
// one at a time in the order handed over, so the store ends exactly as with
// the writes in the loop; at most `depth` batches wait (back-pressure: a
// coordinator that outruns its disk slows down instead of growing). A write
// that fails is rethrown in the main loop by the next submit() or drain(),
// and nothing after it is written. While it runs, the WAL is copied into the
// database by store::BackgroundCheckpoints, not by the commits (a failed
// checkpoint is reported by drain()).
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "store.hpp"

namespace cafarm::farm {

class StoreWriter {
 public:
  StoreWriter(store::Store& store, std::int64_t campaign_id, std::size_t depth = 2);
  // finish(): what was handed over is written (its errors are dropped: the
  // destructor runs when the coordinator has already failed or drained).
  ~StoreWriter();
  StoreWriter(const StoreWriter&) = delete;
  StoreWriter& operator=(const StoreWriter&) = delete;

  // Hands a batch over; waits while `depth` batches wait. Rethrows an earlier write's error.
  void submit(store::WriteBatch batch);
  // Waits until every batch handed over is written; rethrows a write's error
  // (or a failed checkpoint's, as a StoreError). The store may be used from
  // the calling thread until the next submit().
  void drain();
  // Writes what waits and stops the thread; never throws.
  void finish() noexcept;

 private:
  void run();
  void rethrow_locked();
  store::Store& store_;
  std::int64_t campaign_id_;
  std::size_t depth_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<store::WriteBatch> waiting_;
  bool writing_ = false;
  bool stopping_ = false;
  std::exception_ptr error_;
  std::unique_ptr<store::BackgroundCheckpoints> checkpoints_;
  std::thread thread_;
};

}  // namespace cafarm::farm
