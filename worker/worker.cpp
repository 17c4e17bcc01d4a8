#include "worker.hpp"

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <ostream>
#include <random>
#include <sstream>
#include <thread>

#include "core/validation.hpp"

namespace cafarm::farm {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Runs a batch's jobs on a thread of its own while the worker's thread, the
// only one that uses the bus, watches each job's time (JobBatch::job_time_limit_s).
// A job cannot be stopped from outside its thread (a plug-in's endless loop
// has no point to stop at), so a job past its limit ends the process: the
// worker's thread answers it "timed out", leaves the domain and exits
// (Worker::run); `run`'s local workers are then replaced, a service is
// restarted by its manager (deploy/). One thread for the worker's life, so a
// job costs two uncontended locks, not a thread.
class JobThread {
 public:
  JobThread(JobRunner runner, std::function<bool()> stopping)
      : runner_(std::move(runner)), stopping_(std::move(stopping)), thread_([this] { serve(); }) {}
  ~JobThread() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    changed_.notify_all();
    thread_.join();
  }
  JobThread(const JobThread&) = delete;
  JobThread& operator=(const JobThread&) = delete;

  // Runs `jobs` in order (on SIGTERM, up to the job in hand) and waits for
  // them. Returns their results, or, when one runs past limit_s, the results
  // before it and that job's "timed out" error result, with `timed_out` set:
  // the job's thread is then left running and this object must not be destroyed.
  std::vector<bus::Result> run(std::vector<BatchSpec>& specs, const std::vector<bus::Job>& jobs, double limit_s,
                               bool& timed_out) {
    std::unique_lock<std::mutex> lock(mutex_);
    specs_ = &specs;
    jobs_ = &jobs;
    results_.clear();
    results_.reserve(jobs.size());
    started_ = Clock::now();  // until the job thread starts the first job
    running_ = true;
    changed_.notify_all();
    const auto limit = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(limit_s));
    while (running_) {
      if (changed_.wait_until(lock, started_ + limit, [&] { return !running_; })) break;
      if (!running_ || Clock::now() < started_ + limit) continue;
      abandoned_ = true;  // whatever the job's thread does from now on is not heard
      timed_out = true;
      bus::Result r;
      const bus::Job& job = jobs[results_.size()];
      r.job_number = job.job_number;
      r.encounter_index = job.encounter_index;
      r.spec = job.spec;
      r.ok = false;
      r.error = "timed out after " + number_text(limit_s) +
                " s (the job's time limit: the worker stopped itself to end it, so it runs again elsewhere)";
      r.elapsed_s = seconds_since(started_);
      results_.push_back(std::move(r));
      return results_;
    }
    return std::move(results_);
  }

 private:
  void serve() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      changed_.wait(lock, [&] { return quit_ || running_; });
      if (quit_) return;
      for (std::size_t k = 0; k < jobs_->size(); ++k) {
        // On SIGTERM, finish the job in hand and send what is done; the
        // coordinator re-issues the rest of the batch.
        if (stopping_()) break;
        started_ = Clock::now();
        const bus::Job& job = (*jobs_)[k];
        lock.unlock();
        bus::Result r = run_one(runner_, *specs_, job);
        lock.lock();
        if (abandoned_) return;  // answered as timed out: the process is ending
        results_.push_back(std::move(r));
      }
      running_ = false;
      changed_.notify_all();
    }
  }

  JobRunner runner_;
  std::function<bool()> stopping_;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool running_ = false, quit_ = false, abandoned_ = false;
  Clock::time_point started_ = Clock::now();  // of the job in hand
  std::vector<BatchSpec>* specs_ = nullptr;
  const std::vector<bus::Job>* jobs_ = nullptr;
  std::vector<bus::Result> results_;
  std::thread thread_;  // last: started once the rest is set up
};

}  // namespace

std::string make_worker_id(const bus::Security& security) {
  std::random_device rd;
  std::ostringstream s;
  if (security.enabled()) {
    // Its identity's name first: the only ids its certificate may speak for (bus::speaks_for).
    s << security.identity << "." << getpid() << "-" << std::hex << (rd() & 0xffffffu);
    return s.str();
  }
  s << bus::this_host_name().substr(0, 40) << "-" << getpid() << "-" << std::hex << (rd() & 0xffffffu);
  return s.str().substr(0, bus::kMaxIdLength);
}

Worker::Worker(WorkerOptions options, JobRunner runner) : options_(std::move(options)), runner_(std::move(runner)) {
  if (options_.worker_id.empty()) options_.worker_id = make_worker_id(options_.bus.security);
}

void Worker::request_stop() { stop_.store(true); }

int Worker::run() {
  auto endpoint = std::make_unique<bus::WorkerEndpoint>(options_.worker_id, options_.bus);
  bus::WorkerStatus status;
  status.worker_id = options_.worker_id;
  status.host = bus::this_host_name();
  status.pid = static_cast<std::int32_t>(getpid());
  status.capacity = options_.capacity;
  status.state = bus::WorkerState::idle;
  endpoint->publish_status(status);
  if (options_.log) *options_.log << "cafarm worker " << options_.worker_id << ": ready" << std::endl;
  // Batches not run (issue 26, item 4): the first few of each kind are said.
  std::uint64_t ignored = 0, refused = 0;
  auto note = [&](std::uint64_t& count, const std::string& why) {
    if (options_.log && ++count <= 5) *options_.log << "cafarm worker " << options_.worker_id << ": " << why << std::endl;
  };
  JobThread jobs(runner_, [this] { return stopping(); });

  auto last_job = Clock::now();
  auto last_status = Clock::now();
  auto publish = [&] {
    endpoint->publish_status(status);
    last_status = Clock::now();
  };
  while (!stopping()) {
    std::vector<bus::JobBatch> batches = endpoint->wait_jobs(0.1);
    bool ran = false;
    for (const bus::JobBatch& batch : batches) {
      if (stopping()) break;
      BatchIntake intake = take_batch(batch, status.campaign);
      bus::ResultBatch results;
      results.worker_id = options_.worker_id;
      results.campaign = batch.campaign;
      results.lease_id = batch.lease_id;  // only the lease holder's answer counts
      if (intake.action == BatchIntake::Action::ignore) {
        note(ignored, intake.why);
        continue;
      }
      if (intake.action == BatchIntake::Action::refuse) {
        note(refused, intake.why);
        endpoint->publish_results(results);  // no result: its sender takes the jobs back
        continue;
      }
      ran = true;
      if (intake.binds) {
        // Only a job that can run binds the worker to a campaign (WorkerStatus::campaign).
        status.campaign = batch.campaign;
        last_job = Clock::now();
      }
      status.state = bus::WorkerState::busy;
      publish();
      for (const BatchSpec& spec : intake.specs) results.specs_run.push_back(spec.echo);
      bool timed_out = false;
      results.results = jobs.run(intake.specs, batch.jobs, batch.job_time_limit_s, timed_out);
      for (const bus::Result& r : results.results) {
        status.busy_s += r.elapsed_s;
        ++status.jobs_done;
        if (!r.ok) ++status.jobs_failed;
      }
      if (timed_out) {
        // The job's thread cannot be stopped: the answer goes out, the worker
        // leaves the domain cleanly (its other jobs go back at once, uncounted)
        // and the process ends here, in this scope, which the job's thread
        // still reads (nothing is destroyed, nothing joined).
        if (options_.log)
          *options_.log << "cafarm worker " << options_.worker_id << ": job " << results.results.back().job_number
                        << " " << results.results.back().error << std::endl;
        try {
          endpoint->publish_results(results);
          status.state = bus::WorkerState::stopping;
          endpoint->flush(2.0);
          endpoint->leave(status);
          endpoint.reset();
        } catch (const std::exception& e) {
          if (options_.log) *options_.log << "cafarm worker " << options_.worker_id << ": " << e.what() << std::endl;
        }
        std::fflush(nullptr);
        _exit(kExitJobTimedOut);
      }
      endpoint->publish_results(results);
      if (intake.binds) last_job = Clock::now();
    }
    if (ran) {
      status.state = stopping() ? bus::WorkerState::stopping : bus::WorkerState::idle;
      publish();
      continue;
    }
    if (options_.idle_exit_s > 0 && seconds_since(last_job) > options_.idle_exit_s) break;
    // Free for any campaign again once its coordinator has sent nothing for a while.
    if (!status.campaign.empty() && seconds_since(last_job) > options_.release_after_s) {
      status.campaign.clear();
      publish();
    }
    // An idle worker is heard now and then, so a coordinator that declared
    // it lost (its own stall: Ctrl-Z, a VM pause) takes it back (issue 12).
    if (seconds_since(last_status) > options_.heartbeat_s) publish();
  }
  status.state = bus::WorkerState::stopping;
  endpoint->flush(2.0);
  endpoint->leave(status);
  if (options_.log)
    *options_.log << "cafarm worker " << options_.worker_id << ": stopped after " << status.jobs_done << " jobs ("
                  << status.jobs_failed << " failed)"
                  << (ignored + refused > 0 ? "; " + std::to_string(ignored) + " job batches ignored, " +
                                                  std::to_string(refused) + " refused"
                                            : std::string())
                  << std::endl;
  return 0;
}

}  // namespace cafarm::farm
