#pragma once
// Runs the jobs of a sweep in this process on a pool of threads. Results are
// stored by job number, so their order and bytes never depend on the thread
// count or on scheduling.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "evaluation/digest.hpp"
#include "evaluation/metrics.hpp"
#include "sim/job.hpp"
#include "sim/trace.hpp"
#include "sweep/sweep.hpp"

namespace cafarm {

struct InProcessOptions {
  int threads = 1;
  // Called now and then from the calling thread with (done, total, the
  // remaining time [s]): the ETA of the jobs' observed cost per (condition,
  // logic) and the jobs left of each (sweep/job_cost.hpp, as the farm's
  // coordinator estimates it); nothing before the first job is done.
  std::function<void(std::uint64_t, std::uint64_t, std::optional<double>)> progress;
  // Also measure each job's route deviation (sim/trace.hpp; runs every job with a trace).
  bool route_deviation = false;
};

// One job's outcome: a result, or the error text of a job that failed.
struct JobOutcome {
  JobResult result;
  std::string error;  // empty on success
  RouteDeviation deviation;  // with InProcessOptions::route_deviation
  double elapsed_s = 0.0;    // wall time inside run_job [s], as a worker reports it
};

// Runs every job of the sweep and hands each outcome to `consume`, on the
// calling thread and in job order. The jobs run in run_order: the first
// encounter of every (condition, logic) first, then the rest in job order, so
// that each group's cost is known for the ETA from the start (an expensive
// logic last in the sweep would otherwise be unseen until it begins); results
// never depend on the order. The threads run at most a window of jobs
// (a few thousand) ahead of the last outcome consumed, so memory stays flat
// whatever the job count (issue 26, item 8: 5 x 10^7 jobs held every
// outcome, 8.6 GB). An exception from `consume` stops the run and propagates.
void run_sweep_in_process(const Sweep& sweep, const InProcessOptions& options,
                          const std::function<void(std::uint64_t job, const JobOutcome& outcome)>& consume);
// The same, every outcome kept (for sweeps of a size that fits).
std::vector<JobOutcome> run_sweep_in_process(const Sweep& sweep, const InProcessOptions& options);
// The job run k-th of a sweep's job_count() jobs.
std::uint64_t run_order(const Sweep& sweep, std::uint64_t k);

// What is kept of a sweep's outcomes as they go by in job order: counts per
// (condition, logic) in sweep order (index c * logics + l; failed jobs left
// out), optionally per random subset of the encounters, and the digest.
class OutcomeTally {
 public:
  // `subset_of`: each encounter's subset (evaluation/subsets.hpp), or empty for no subset counts.
  explicit OutcomeTally(const Sweep& sweep, std::vector<int> subset_of = {}, int subsets = 0);
  // Outcomes must be added in job order (the digest's order).
  void add(std::uint64_t job, const JobOutcome& outcome);
  const std::vector<OutcomeCounts>& counts() const { return counts_; }
  // [group][subset]
  const std::vector<std::vector<OutcomeCounts>>& by_subset() const { return by_subset_; }
  std::uint64_t failed() const { return failed_; }
  std::string digest() { return digest_.hex(); }  // once, after the last add

 private:
  JobNumbering numbering_;
  std::vector<int> subset_of_;
  std::vector<OutcomeCounts> counts_;
  std::vector<std::vector<OutcomeCounts>> by_subset_;
  std::uint64_t failed_ = 0;
  ResultsDigest digest_;
};

// SHA-256 digest of the results in job order (evaluation/digest.hpp); a failed
// job contributes its error text, so a failure also changes the digest.
std::string digest_outcomes(const Sweep& sweep, const std::vector<JobOutcome>& outcomes);

}  // namespace cafarm
