#include "sim/in_process.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "sweep/job_cost.hpp"

namespace cafarm {

std::uint64_t run_order(const Sweep& sweep, std::uint64_t k) {
  const std::uint64_t groups = sweep.group_count(), encounters = sweep.encounter_count;
  if (k < groups) return k * encounters;  // the first encounter of group k
  const std::uint64_t m = k - groups;     // then encounters 1.. of each group
  return (m / (encounters - 1)) * encounters + m % (encounters - 1) + 1;
}

void run_sweep_in_process(const Sweep& sweep, const InProcessOptions& options,
                          const std::function<void(std::uint64_t job, const JobOutcome& outcome)>& consume) {
  const std::uint64_t total = sweep.job_count();
  const std::uint64_t groups = sweep.group_count(), encounters = sweep.encounter_count;
  const int threads = std::max(1, options.threads);
  // The first job of each group runs first (run_order) and waits in a probe
  // slot of its own until it is consumed; the others run in job order, slot
  // job % window holding an outcome from when it is run until it is consumed.
  // The lowest job not yet consumed is always inside the window, so the
  // threads never all wait for room.
  const std::uint64_t window = std::max<std::uint64_t>(4096, 64 * static_cast<std::uint64_t>(threads));
  struct Slot {
    JobOutcome outcome;
    bool ready = false;
  };
  std::vector<Slot> probes(static_cast<std::size_t>(groups));
  std::vector<Slot> slots(static_cast<std::size_t>(std::min(window, std::max<std::uint64_t>(total, 1))));
  auto is_probe = [&](std::uint64_t job) { return job % encounters == 0; };
  auto slot_of = [&](std::uint64_t job) -> Slot& {
    return is_probe(job) ? probes[static_cast<std::size_t>(job / encounters)] : slots[job % slots.size()];
  };
  std::mutex mutex;
  std::condition_variable ready_cv, room_cv;
  std::uint64_t next = 0, consumed = 0, done = 0;
  bool stop = false;
  // (job, elapsed) of the jobs finished since the calling thread last looked, for the ETA's cost model.
  std::vector<std::pair<std::uint64_t, double>> finished;
  auto work = [&] {
    for (;;) {
      std::uint64_t job = 0;
      {
        std::unique_lock<std::mutex> lock(mutex);
        if (stop || next >= total) return;
        job = run_order(sweep, next++);
        if (!is_probe(job)) room_cv.wait(lock, [&] { return stop || job < consumed + slots.size(); });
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
        if (options.progress) finished.emplace_back(job, outcome.elapsed_s);
        ++done;
        Slot& slot = slot_of(job);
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
    // The ETA: the observed cost per (condition, logic) and the jobs left of
    // each (sweep/job_cost.hpp, as the farm's coordinator estimates it).
    std::optional<JobCostModel> cost;
    if (options.progress) {
      cost.emplace(sweep);
      for (std::uint64_t job = 0; job < total; ++job) cost->add_remaining(job);
    }
    const auto started = std::chrono::steady_clock::now();
    auto last_progress = started;
    std::vector<std::pair<std::uint64_t, double>> seen;
    // Called without the lock held.
    auto report = [&] {
      if (!options.progress || std::chrono::steady_clock::now() - last_progress < std::chrono::milliseconds(50)) return;
      std::uint64_t now_done = 0;
      {
        const std::lock_guard<std::mutex> lock(mutex);
        seen.swap(finished);
        now_done = done;
      }
      for (const auto& [job, elapsed_s] : seen) cost->observe(job, elapsed_s);
      seen.clear();
      last_progress = std::chrono::steady_clock::now();
      options.progress(now_done, total, cost->eta_s(std::chrono::duration<double>(last_progress - started).count()));
    };
    for (std::uint64_t job = 0; job < total; ++job) {
      Slot& slot = slot_of(job);
      {
        std::unique_lock<std::mutex> lock(mutex);
        while (!slot.ready) {
          ready_cv.wait_for(lock, std::chrono::milliseconds(50));
          lock.unlock();
          report();
          lock.lock();
        }
      }
      report();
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
  if (options.progress) options.progress(total, total, 0.0);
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

std::string digest_outcomes(const Sweep& sweep, const std::vector<JobOutcome>& outcomes) {
  OutcomeTally tally(sweep);
  for (std::uint64_t job = 0; job < outcomes.size(); ++job) tally.add(job, outcomes[job]);
  return tally.digest();
}

}  // namespace cafarm
