#include "samples.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/validation.hpp"
#include "sweep/sweep.hpp"

namespace cafarm::bus {

namespace {
// The store's INTEGER columns are signed 64-bit: a larger count would come back negative.
constexpr auto kMaxCount = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
}  // namespace

std::vector<std::string> status_problems(const WorkerStatus& s) {
  std::vector<std::string> out;
  check(out, s.pid > 0, "pid = " + std::to_string(s.pid) + ": allowed [1, 2147483647]");
  check(out, s.jobs_done <= kMaxCount, "jobs_done = " + std::to_string(s.jobs_done) + ": allowed [0, 2^63 - 1]");
  check(out, s.jobs_failed <= s.jobs_done,
        "jobs_failed = " + std::to_string(s.jobs_failed) + ": allowed [0, jobs_done = " + std::to_string(s.jobs_done) + "]");
  check_range(out, "busy_s", s.busy_s, 0.0, kMaxBusyS, false, "s");
  const auto state = static_cast<unsigned>(s.state);
  check(out, state <= static_cast<unsigned>(WorkerState::stopping),
        "state = " + std::to_string(state) + ": allowed 0 (idle), 1 (busy), 2 (stopping)");
  return out;
}

double longest_elapsed_s(double lease_age_s) {
  // A job starts after its batch was handed out: it cannot have run longer than its lease exists.
  return 1.01 * (std::isfinite(lease_age_s) ? std::max(0.0, lease_age_s) : 0.0) + 1.0;
}

std::vector<std::string> result_sample_problems(const Result& r, double lease_age_s) {
  std::vector<std::string> out;
  check_range(out, "elapsed_s", r.elapsed_s, 0.0, longest_elapsed_s(lease_age_s), false, "s");
  if (r.ok) {
    for (std::string& p : result_problems(r.result)) out.push_back(std::move(p));
  } else {
    check(out, !r.error.empty(), "an error result without its message");
  }
  return out;
}

std::vector<std::string> job_batch_problems(const JobBatch& b) {
  std::vector<std::string> out;
  check(out, !b.campaign.empty(), "no campaign token");
  check(out, b.lease_id != 0, "lease_id = 0: allowed [1, 2^64 - 1]");
  check_range(out, "job_time_limit_s", b.job_time_limit_s, kMinJobTimeLimitS, kMaxJobTimeLimitS, false, "s");
  check(out, !b.jobs.empty(), "it has no job");
  for (const Job& job : b.jobs) {
    // The first bad job names the problem; the rest would say the same.
    const std::size_t before = out.size();
    check(out, job.job_number < kMaxSweepJobs,
          "job_number = " + std::to_string(job.job_number) + ": allowed [0, " + std::to_string(kMaxSweepJobs - 1) + "]");
    check(out, job.encounter_index < kMaxSweepJobs,
          "encounter_index = " + std::to_string(job.encounter_index) + ": allowed [0, " +
              std::to_string(kMaxSweepJobs - 1) + "]");
    check(out, job.spec < b.specs.size(),
          "spec = " + std::to_string(job.spec) + " of job " + std::to_string(job.job_number) + ": allowed [0, " +
              std::to_string(b.specs.size()) + ") (the batch's specs)");
    if (out.size() > before) break;
  }
  return out;
}

}  // namespace cafarm::bus
