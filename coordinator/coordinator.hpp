#pragma once
// The coordinator: owns one campaign of the store. It hands jobs to the live
// workers in batches (each job to one worker at a time), re-issues the jobs of
// workers that died or left and of leases that expired, checks every result
// against its job and its lease (leases.hpp), records exactly one result per
// job in batched transactions and prints progress. Killed at any point, it
// can be restarted on the same store (resume) and finishes with the same results.
#include <atomic>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "bus.hpp"
#include "store.hpp"

namespace cafarm::farm {

enum class ProgressStyle { automatic, tty, log, none };

struct CoordinatorOptions {
  bus::BusOptions bus;
  // A job unanswered this long after hand-out is re-issued: lease_cost_factor x
  // its (condition, logic)'s observed mean cost, within [min_lease_s, lease_s];
  // lease_s before any job has been measured [s].
  double lease_s = 600.0;
  double min_lease_s = 10.0;
  double lease_cost_factor = 50.0;
  // The longest a job may run on a worker (JobBatch::job_time_limit_s; issue 26,
  // item 5): job_timeout_s when above 0 (--job-timeout), else
  // job_timeout_cost_factor x its (condition, logic)'s observed mean cost, at
  // least min_job_timeout_s, and unmeasured_job_timeout_s before that group's
  // first result [s]. A worker whose job passes it answers "timed out after N s"
  // and stops itself (`run` replaces it); that is an attempt (max_attempts).
  double job_timeout_s = 0.0;
  double min_job_timeout_s = 60.0;
  double job_timeout_cost_factor = 100.0;
  double unmeasured_job_timeout_s = 600.0;
  // A worker id whose process (pid, host) changes again within this long is ignored until it settles [s].
  double restart_flap_s = 5.0;
  double settle_s = 0.5;             // after start, collect replayed status/results this long before assigning [s]
  std::uint32_t max_batch = 256;     // jobs per batch at most
  double target_batch_s = 0.05;      // a batch aims at this much work on one worker [s]
  std::uint32_t batches_in_flight = 3;  // outstanding batches per worker (prefetch)
  double flush_interval_s = 0.25;    // results are written at least this often [s]
  std::size_t flush_results = 4096;  // ... or when this many are waiting
  ProgressStyle progress = ProgressStyle::automatic;  // automatic: updating line on a terminal, log lines otherwise
  double log_interval_s = 5.0;       // period of plain progress lines [s]
  std::ostream* out = nullptr;       // progress and events (nullptr: std::cerr)
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by SIGINT) to flush and return early
  // A job that fails is handed to another worker (one that has not failed it)
  // while one is on the domain, up to this many attempts in all, before its
  // error is recorded: a broken host cannot fail a campaign's jobs alone.
  // A worker lost (its liveliness gone: died, say a plug-in's segfault, or cut
  // off, or restarted) while running a job alone is an attempt too, so a
  // poison job is recorded as failed with the reason after this many. A hung
  // worker (lease expired) is not counted: a silent stranger must not be
  // able to fail a job.
  std::uint32_t max_attempts = 3;
  // A worker with at least this many failed jobs in this campaign, and more
  // failures than successes, gets no more jobs of it (quarantine).
  std::uint32_t quarantine_after = 5;
};

struct CampaignSummary {
  std::int64_t campaign_id = 0;
  std::uint64_t jobs = 0, done = 0, failed = 0;
  std::uint64_t duplicates = 0, rejected = 0, reissued = 0;
  std::uint64_t status_refused = 0;  // status samples refused for a bad number (bus::status_problems)
  // Why a campaign whose every job is counted is not finished: its store
  // breaks the invariant (store::Store::completion_problems); empty otherwise.
  std::vector<std::string> store_problems;
  double wall_s = 0.0;
  // Sum of the workers' wall time inside run_job for the jobs recorded by this
  // run [s] (ResultBatch elapsed_s): the job cost as the workers saw it.
  double job_busy_s = 0.0;
  // The campaign's tail [s]: from the last result of the worker that finished
  // first to the campaign's end (issue 14, item 2: the last jobs spread over
  // every worker keep it short); 0 with fewer than two workers that answered.
  double tail_s = 0.0;
  bool complete = false;  // false when stopped early
};

// Runs (or resumes) a campaign until every job has a result or options.stop is set.
CampaignSummary run_coordinator(store::Store& store, std::int64_t campaign_id, const CoordinatorOptions& options);

// Samples the encounter variables with the encounter model (for the encounters table).
store::EncounterSampler default_encounter_sampler();

}  // namespace cafarm::farm
