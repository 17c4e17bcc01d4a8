#pragma once
// The ranges of the numbers a farm sample may carry (issue 26, items 1, 2 and
// 4): every numeric field of a worker status, a result and a job batch that
// crosses the bus is checked here before it touches the store or a decision.
// Each function gives one message per bad field, naming it and its allowed
// range (common/core/validation.hpp); an empty list is a sample to use. A
// coordinator or worker refuses a sample with any problem and counts it: a
// NaN busy time stopped the coordinator on the store's NOT NULL, NaN job
// times were stored as "duplicates" and the campaign called finished.
// Without DDS (the fuzz targets link it alone).
#include <string>
#include <vector>

#include "bus.hpp"

namespace cafarm::bus {

// The largest busy time a worker may report [s]: about 32 years, more than
// any process runs; finite, so the store's REAL column and the sums hold it.
inline constexpr double kMaxBusyS = 1e9;

// A status sample: pid, counters, busy time and state (protocol and build are
// compared with the coordinator's own, coordinator.cpp).
std::vector<std::string> status_problems(const WorkerStatus& status);

// One result of a batch answering a lease handed out `lease_age_s` ago: its
// time inside run_job is finite, not negative and no longer than the lease
// has existed (1 % and 1 s more for another host's clock); an error result has
// its message; a result's fields are one a simulation can give (result_problems).
std::vector<std::string> result_sample_problems(const Result& result, double lease_age_s);

// The longest time inside run_job a result of a lease handed out
// `lease_age_s` ago can report [s]: 1.01 x that age + 1 s (0 for an age that is not finite).
double longest_elapsed_s(double lease_age_s);

// A job batch as a worker takes it: a campaign token, a lease id (never 0),
// at least one job, job numbers and encounter indices within a sweep's
// (kMaxSweepJobs), every job naming one of the batch's specs, a time limit
// within [kMinJobTimeLimitS, kMaxJobTimeLimitS] (bus.hpp).
std::vector<std::string> job_batch_problems(const JobBatch& batch);

}  // namespace cafarm::bus
