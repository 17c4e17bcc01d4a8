#pragma once
// A farm worker: joins the DDS domain, announces itself and its free capacity
// on the status topic, runs the job batches addressed to it one job at a time
// (Ipopt in the planner is not thread-safe: one worker process per core), and
// publishes one result batch per job batch. It holds no campaign state: killing
// it loses only the jobs in hand, which the coordinator re-issues. A job that
// passes its batch's time limit is answered "timed out" and ends the process
// (its thread cannot be stopped): Worker::run exits with kExitJobTimedOut.
#include <atomic>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "bus.hpp"
#include "sim/job.hpp"

namespace cafarm::farm {

using JobRunner = std::function<JobResult(const JobSpec&)>;

// cafarm::run_job (the full simulation stack).
JobRunner default_job_runner();

struct WorkerOptions {
  bus::BusOptions bus;
  std::string worker_id;             // empty: make_worker_id()
  std::uint32_t capacity = 1024;     // announced queue room [jobs]; 0 would take no work
  double idle_exit_s = 0.0;          // exit after this long without a job [s]; 0: never
  // The worker announces the campaign of its last batch (WorkerStatus::campaign:
  // other coordinators leave it alone) until it has had no job this long [s].
  double release_after_s = 5.0;
  // An idle worker republishes its status this often [s] (a heartbeat), so a
  // coordinator that declared it lost during its own stall re-admits it.
  double heartbeat_s = 1.0;
  std::ostream* log = nullptr;       // one line per start/stop (nullptr: silent)
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by a SIGTERM handler) to stop like request_stop()
};

// The exit status of a worker process that stopped itself because a job
// passed its time limit (as timeout(1)'s): `run` starts another in its place.
inline constexpr int kExitJobTimedOut = 124;

class Worker {
 public:
  Worker(WorkerOptions options, JobRunner runner);
  // Serves until request_stop() (or idle_exit_s), then disposes its status,
  // waits for its results to be acknowledged and leaves the domain. Returns 0.
  // A job past its batch's time limit is answered "timed out after N s", the
  // worker leaves the domain and the process exits (_exit) with kExitJobTimedOut.
  int run();
  // Thread-safe; the job in hand is finished first.
  void request_stop();
  const std::string& worker_id() const { return options_.worker_id; }

 private:
  WorkerOptions options_;
  bool stopping() const { return stop_.load() || (options_.stop != nullptr && options_.stop->load()); }
  JobRunner runner_;
  std::atomic<bool> stop_{false};
};

// The start-up check of a worker: runs one job of each logic family (the
// baseline and the planning logic) through `runner`, so a host that cannot
// run jobs (its data missing or unreadable, a broken solver library) says so
// before it announces itself, instead of failing every job it is given.
// Throws std::runtime_error naming the job and what failed.
void check_can_run_jobs(const JobRunner& runner);

// One of a batch's group specs (JobBatch::specs) as the worker reads it,
// once per batch: at most bus::kMaxSpecText bytes, parsed and validated.
struct BatchSpec {
  std::optional<JobSpec> spec;  // empty when it cannot run; `error` says why
  std::string error;
  std::string echo;             // what ResultBatch::specs_run says it ran
};
BatchSpec read_batch_spec(const std::string& text);

// What a worker does with a job batch before it runs anything (issue 26,
// item 4): ignore one with a bad number or no job (bus::job_batch_problems),
// refuse one of another campaign than the one it works for (answered without
// results, so its sender takes the jobs back at once), else run it. Only a
// batch with a job that can run binds the worker to its campaign.
struct BatchIntake {
  enum class Action { ignore, refuse, run };
  Action action = Action::run;
  std::string why;               // ignore, refuse: what the worker says
  std::vector<BatchSpec> specs;  // run: each of the batch's specs as read
  bool binds = false;            // run: the worker works for the batch's campaign from now
};
BatchIntake take_batch(const bus::JobBatch& batch, const std::string& bound_campaign);

// Runs one job of a batch through the runner (its spec: specs[job.spec] with
// job.encounter_index); a std::exception, or a spec that cannot run, becomes
// an error result.
bus::Result run_one(const JobRunner& runner, std::vector<BatchSpec>& specs, const bus::Job& job);

// "<host>-<pid>-<random hex>", at most 63 characters; with DDS Security
// "<identity>.<pid>-<random hex>" (at most 40 + 18 characters).
std::string make_worker_id(const bus::Security& security);

}  // namespace cafarm::farm
