#include "worker.hpp"

#include <unistd.h>

#include <chrono>
#include <ostream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

namespace cafarm::farm {

static_assert(bus::kMaxSpecText == kMaxJobSpecText, "a sweep's check of its plug-in specs' size (kMaxJobSpecText) must be the worker's bound");

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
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

BatchSpec read_batch_spec(const std::string& text) {
  BatchSpec b;
  // Echoed back whole only when it could be a spec (the error says why not).
  b.echo = text.size() <= bus::kMaxSpecText ? text : text.substr(0, 256);
  try {
    // A job spec is at most kMaxSpecText (a resolved logic table included): a longer one is refused unparsed.
    if (text.size() > bus::kMaxSpecText)
      throw std::invalid_argument("job spec of " + std::to_string(text.size()) + " bytes: allowed at most " +
                                  std::to_string(bus::kMaxSpecText));
    JobSpec spec = nlohmann::json::parse(text).get<JobSpec>();
    // Echo what is actually run, so the coordinator can check it against its job table.
    b.echo = nlohmann::json(spec).dump();
    validate(spec);  // nothing it checks depends on the encounter index
    b.spec = std::move(spec);
  } catch (const std::exception& e) {
    b.error = e.what();
    if (b.error.empty()) b.error = "unknown error";
  }
  return b;
}

bus::Result run_one(const JobRunner& runner, std::vector<BatchSpec>& specs, const bus::Job& job) {
  bus::Result r;
  r.job_number = job.job_number;
  r.encounter_index = job.encounter_index;
  r.spec = job.spec;
  const auto start = Clock::now();
  try {
    if (job.spec >= specs.size())
      throw std::invalid_argument("job " + std::to_string(job.job_number) + " names spec " + std::to_string(job.spec) +
                                  " of a batch of " + std::to_string(specs.size()));
    BatchSpec& b = specs[job.spec];
    if (!b.spec) throw std::invalid_argument(b.error);
    b.spec->encounter_index = job.encounter_index;
    r.result = runner(*b.spec);
    r.ok = true;
  } catch (const std::exception& e) {
    r.ok = false;
    r.error = e.what();
    if (r.error.empty()) r.error = "unknown error";
  } catch (...) {
    r.ok = false;
    r.error = "unknown exception";
  }
  r.elapsed_s = seconds_since(start);
  return r;
}

Worker::Worker(WorkerOptions options, JobRunner runner) : options_(std::move(options)), runner_(std::move(runner)) {
  if (options_.worker_id.empty()) options_.worker_id = make_worker_id(options_.bus.security);
}

void Worker::request_stop() { stop_.store(true); }

int Worker::run() {
  bus::WorkerEndpoint endpoint(options_.worker_id, options_.bus);
  bus::WorkerStatus status;
  status.worker_id = options_.worker_id;
  status.host = bus::this_host_name();
  status.pid = static_cast<std::int32_t>(getpid());
  status.capacity = options_.capacity;
  status.state = bus::WorkerState::idle;
  endpoint.publish_status(status);
  if (options_.log) *options_.log << "cafarm worker " << options_.worker_id << ": ready" << std::endl;

  auto last_job = Clock::now();
  auto last_status = Clock::now();
  auto publish = [&] {
    endpoint.publish_status(status);
    last_status = Clock::now();
  };
  while (!stopping()) {
    std::vector<bus::JobBatch> batches = endpoint.wait_jobs(0.1);
    if (batches.empty()) {
      if (options_.idle_exit_s > 0 && seconds_since(last_job) > options_.idle_exit_s) break;
      // Free for any campaign again once its coordinator has sent nothing for a while.
      if (!status.campaign.empty() && seconds_since(last_job) > options_.release_after_s) {
        status.campaign.clear();
        publish();
      }
      // An idle worker is heard now and then, so a coordinator that declared
      // it lost (its own stall: Ctrl-Z, a VM pause) takes it back (issue 12).
      if (seconds_since(last_status) > options_.heartbeat_s) publish();
      continue;
    }
    for (const bus::JobBatch& batch : batches) {
      if (stopping()) break;
      status.state = bus::WorkerState::busy;
      status.campaign = batch.campaign;
      publish();
      bus::ResultBatch results;
      results.worker_id = options_.worker_id;
      results.campaign = batch.campaign;
      results.lease_id = batch.lease_id;  // only the lease holder's answer counts
      std::vector<BatchSpec> specs;
      specs.reserve(batch.specs.size());
      for (const std::string& text : batch.specs) {
        specs.push_back(read_batch_spec(text));
        results.specs_run.push_back(specs.back().echo);
      }
      results.results.reserve(batch.jobs.size());
      for (const bus::Job& job : batch.jobs) {
        // On SIGTERM, finish the job in hand and send what is done; the
        // coordinator re-issues the rest of the batch.
        if (stopping()) break;
        bus::Result r = run_one(runner_, specs, job);
        status.busy_s += r.elapsed_s;
        ++status.jobs_done;
        if (!r.ok) ++status.jobs_failed;
        results.results.push_back(std::move(r));
      }
      endpoint.publish_results(results);
      last_job = Clock::now();
    }
    status.state = stopping() ? bus::WorkerState::stopping : bus::WorkerState::idle;
    publish();
  }
  status.state = bus::WorkerState::stopping;
  endpoint.flush(2.0);
  endpoint.leave(status);
  if (options_.log)
    *options_.log << "cafarm worker " << options_.worker_id << ": stopped after " << status.jobs_done << " jobs ("
                  << status.jobs_failed << " failed)" << std::endl;
  return 0;
}

}  // namespace cafarm::farm
