#include "store_writer.hpp"

#include <utility>

namespace cafarm::farm {

StoreWriter::StoreWriter(store::Store& store, std::int64_t campaign_id, std::size_t depth)
    : store_(store), campaign_id_(campaign_id), depth_(depth < 1 ? 1 : depth) {
  checkpoints_ = std::make_unique<store::BackgroundCheckpoints>(store_);
  thread_ = std::thread([this] { run(); });
}

StoreWriter::~StoreWriter() { finish(); }

void StoreWriter::rethrow_locked() {
  if (error_) std::rethrow_exception(error_);
}

void StoreWriter::submit(store::WriteBatch batch) {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return error_ || waiting_.size() < depth_; });
  rethrow_locked();
  waiting_.push_back(std::move(batch));
  changed_.notify_all();
}

void StoreWriter::drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return error_ || (waiting_.empty() && !writing_); });
  rethrow_locked();
  if (const std::string failed = checkpoints_ ? checkpoints_->error() : ""; !failed.empty())
    throw store::StoreError(failed);
}

void StoreWriter::finish() noexcept {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
  checkpoints_.reset();  // one last checkpoint; the store's own checkpoints again
}

void StoreWriter::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stopping_ || !waiting_.empty(); });
    if (waiting_.empty()) return;  // stopping, and everything handed over is written (a failed write emptied it)
    store::WriteBatch batch = std::move(waiting_.front());
    waiting_.pop_front();
    writing_ = true;
    lock.unlock();
    std::exception_ptr failed;
    try {
      store_.write(campaign_id_, batch);
    } catch (...) {
      failed = std::current_exception();
    }
    lock.lock();
    writing_ = false;
    if (failed) {
      error_ = failed;
      waiting_.clear();  // nothing after a failed write is written
    }
    changed_.notify_all();
  }
}

}  // namespace cafarm::farm
