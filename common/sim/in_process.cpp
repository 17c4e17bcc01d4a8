#include "sim/in_process.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

namespace cafarm {

void run_sweep_in_process(const Sweep& sweep, const InProcessOptions& options,
                          const std::function<void(std::uint64_t job, const JobOutcome& outcome)>& consume) {
  const std::uint64_t total = sweep.job_count();
  const int threads = std::max(1, options.threads);
  // Slot job % window holds job's outcome from when it is run until it is consumed.
  const std::uint64_t window = std::max<std::uint64_t>(4096, 64 * static_cast<std::uint64_t>(threads));
  struct Slot {
    JobOutcome outcome;
    bool ready = false;
  };
  std::vector<Slot> slots(static_cast<std::size_t>(std::min(window, std::max<std::uint64_t>(total, 1))));
  std::mutex mutex;
  std::condition_variable ready_cv, room_cv;
  std::uint64_t next = 0, consumed = 0;
  bool stop = false;
  auto work = [&] {
    for (;;) {
      std::uint64_t job = 0;
      {
        std::unique_lock<std::mutex> lock(mutex);
        if (stop || next >= total) return;
        job = next++;
        room_cv.wait(lock, [&] { return stop || job < consumed + slots.size(); });
        if (stop) return;
      }
      JobOutcome outcome;
      const auto start = std::chrono::steady_clock::now();
      try {
        if (options.route_deviation) {
          JobTrace trace;
          outcome.result = run_job(sweep.job(job), &trace);
          outcome.deviation = route_deviation(trace);
        } else {
          outcome.result = run_job(sweep.job(job));
        }
      } catch (const std::exception& e) {
        outcome.error = e.what();
      }
      outcome.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      {
        const std::lock_guard<std::mutex> lock(mutex);
        Slot& slot = slots[job % slots.size()];
        slot.outcome = std::move(outcome);
        slot.ready = true;
      }
      ready_cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(work);
  auto finish = [&] {
    {
      const std::lock_guard<std::mutex> lock(mutex);
      stop = true;
    }
    room_cv.notify_all();
    for (auto& t : pool) t.join();
  };
  try {
    auto last_progress = std::chrono::steady_clock::now();
    auto report = [&](std::uint64_t done) {
      if (!options.progress || std::chrono::steady_clock::now() - last_progress < std::chrono::milliseconds(50)) return;
      options.progress(done, total);
      last_progress = std::chrono::steady_clock::now();
    };
    for (std::uint64_t job = 0; job < total; ++job) {
      Slot& slot = slots[job % slots.size()];
      {
        std::unique_lock<std::mutex> lock(mutex);
        while (!slot.ready) {
          ready_cv.wait_for(lock, std::chrono::milliseconds(50));
          lock.unlock();
          report(job);
          lock.lock();
        }
      }
      report(job);
      // The slot is this thread's until it is handed back below.
      consume(job, slot.outcome);
      {
        const std::lock_guard<std::mutex> lock(mutex);
        slot.ready = false;
        slot.outcome = JobOutcome{};
        ++consumed;
      }
      room_cv.notify_all();
    }
  } catch (...) {
    finish();
    throw;
  }
  finish();
  if (options.progress) options.progress(total, total);
}

std::vector<JobOutcome> run_sweep_in_process(const Sweep& sweep, const InProcessOptions& options) {
  std::vector<JobOutcome> outcomes;
  outcomes.reserve(sweep.job_count());
  run_sweep_in_process(sweep, options, [&](std::uint64_t, const JobOutcome& o) { outcomes.push_back(o); });
  return outcomes;
}

OutcomeTally::OutcomeTally(const Sweep& sweep, std::vector<int> subset_of, int subsets)
    : numbering_(sweep.numbering()),
      subset_of_(std::move(subset_of)),
      counts_(sweep.group_count()),
      by_subset_(subset_of_.empty() ? 0 : sweep.group_count(),
                 std::vector<OutcomeCounts>(static_cast<std::size_t>(std::max(0, subsets)))),
      digest_(sweep.digest_labels()) {}

void OutcomeTally::add(std::uint64_t job, const JobOutcome& outcome) {
  if (!outcome.error.empty()) {
    ++failed_;
    digest_.add(job, "error: " + outcome.error);
    return;
  }
  digest_.add(job, outcome.result);
  counts_[numbering_.group(job)].add(outcome.result);
  if (!subset_of_.empty())
    by_subset_[numbering_.group(job)][static_cast<std::size_t>(subset_of_[numbering_.encounter(job)])].add(outcome.result);
}

std::vector<OutcomeCounts> count_outcomes(const Sweep& sweep, const std::vector<JobOutcome>& outcomes) {
  OutcomeTally tally(sweep);
  for (std::uint64_t job = 0; job < outcomes.size(); ++job) tally.add(job, outcomes[job]);
  return tally.counts();
}

std::vector<std::vector<OutcomeCounts>> count_outcomes_by_subset(const Sweep& sweep,
                                                                 const std::vector<JobOutcome>& outcomes,
                                                                 const std::vector<int>& subset_of, int subsets) {
  OutcomeTally tally(sweep, subset_of, subsets);
  for (std::uint64_t job = 0; job < outcomes.size(); ++job) tally.add(job, outcomes[job]);
  return tally.by_subset();
}

std::string digest_outcomes(const Sweep& sweep, const std::vector<JobOutcome>& outcomes) {
  OutcomeTally tally(sweep);
  for (std::uint64_t job = 0; job < outcomes.size(); ++job) tally.add(job, outcomes[job]);
  return tally.digest();
}

}  // namespace cafarm
