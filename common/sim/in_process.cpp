#include "sim/in_process.hpp"

#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>

#include "evaluation/digest.hpp"
#include "sweep/job_cost.hpp"

namespace cafarm {

std::uint64_t run_order(const Sweep& sweep, std::uint64_t k) {
  const std::uint64_t groups = sweep.group_count(), encounters = sweep.encounter_count;
  if (k < groups) return k * encounters;  // the first encounter of group k
  const std::uint64_t m = k - groups;     // then encounters 1.. of each group
  return (m / (encounters - 1)) * encounters + m % (encounters - 1) + 1;
}

std::vector<JobOutcome> run_sweep_in_process(const Sweep& sweep, const InProcessOptions& options) {
  const std::uint64_t total = sweep.job_count();
  std::vector<JobOutcome> outcomes(total);
  std::atomic<std::uint64_t> next{0}, done{0};
  // Jobs finished since the progress thread last looked, for the cost model.
  std::mutex finished_mutex;
  std::vector<std::uint64_t> finished;
  auto work = [&] {
    for (std::uint64_t k = next++; k < total; k = next++) {
      const std::uint64_t job = run_order(sweep, k);
      const auto start = std::chrono::steady_clock::now();
      try {
        if (options.route_deviation) {
          JobTrace trace;
          outcomes[job].result = run_job(sweep.job(job), &trace);
          outcomes[job].deviation = route_deviation(trace);
        } else {
          outcomes[job].result = run_job(sweep.job(job));
        }
      } catch (const std::exception& e) {
        outcomes[job].error = e.what();
      }
      outcomes[job].elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (options.progress) {
        const std::lock_guard<std::mutex> lock(finished_mutex);
        finished.push_back(job);
      }
      ++done;
    }
  };
  const int threads = std::max(1, options.threads);
  std::vector<std::thread> pool;
  if (options.progress) {
    // All threads work; the calling thread only reports progress.
    JobCostModel cost(sweep);
    for (std::uint64_t job = 0; job < total; ++job) cost.add_remaining(job);
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::uint64_t> seen;
    auto learn = [&] {
      {
        const std::lock_guard<std::mutex> lock(finished_mutex);
        seen.swap(finished);
      }
      for (const std::uint64_t job : seen) cost.observe(job, outcomes[job].elapsed_s);  // written before the push
      seen.clear();
    };
    for (int i = 0; i < threads; ++i) pool.emplace_back(work);
    while (done.load() < total) {
      learn();
      const std::uint64_t now_done = done.load();
      options.progress(now_done, total,
                       cost.eta_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    options.progress(total, total, 0.0);
  } else {
    for (int i = 1; i < threads; ++i) pool.emplace_back(work);
    work();
  }
  for (auto& t : pool) t.join();
  return outcomes;
}

std::vector<OutcomeCounts> count_outcomes(const Sweep& sweep, const std::vector<JobOutcome>& outcomes) {
  std::vector<OutcomeCounts> counts(sweep.group_count());
  const JobNumbering numbering = sweep.numbering();
  for (std::uint64_t job = 0; job < outcomes.size(); ++job) {
    if (!outcomes[job].error.empty()) continue;
    counts[numbering.group(job)].add(outcomes[job].result);
  }
  return counts;
}

std::vector<std::vector<OutcomeCounts>> count_outcomes_by_subset(const Sweep& sweep,
                                                                 const std::vector<JobOutcome>& outcomes,
                                                                 const std::vector<int>& subset_of, int subsets) {
  std::vector<std::vector<OutcomeCounts>> counts(sweep.group_count(),
                                                 std::vector<OutcomeCounts>(static_cast<std::size_t>(subsets)));
  const JobNumbering numbering = sweep.numbering();
  for (std::uint64_t job = 0; job < outcomes.size(); ++job) {
    if (!outcomes[job].error.empty()) continue;
    counts[numbering.group(job)][static_cast<std::size_t>(subset_of[numbering.encounter(job)])].add(outcomes[job].result);
  }
  return counts;
}

std::string digest_outcomes(const Sweep& sweep, const std::vector<JobOutcome>& outcomes) {
  ResultsDigest digest;
  for (const std::string& line : sweep.digest_parameter_lines()) digest.add_parameter_line(line);
  for (std::uint64_t job = 0; job < outcomes.size(); ++job) {
    if (outcomes[job].error.empty())
      digest.add(job, outcomes[job].result);
    else
      digest.add(job, "error: " + outcomes[job].error);
  }
  return digest.hex();
}

}  // namespace cafarm
