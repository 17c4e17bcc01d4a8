// A job batch as a worker receives it off the bus (farm.idl JobBatch: any
// campaign, lease id, time limit, job numbers and spec indices, any spec
// texts; worker/batch.cpp take_batch, then run_one per job with a runner that
// simulates nothing): ignored, refused or run (issue 26, item 4: empty batches
// of a foreign campaign took the workers from theirs). Properties: no crash,
// no exception out of take_batch or run_one; an ignored or refused batch says
// why; a batch that is run has a usable time limit and jobs naming its specs;
// a worker working for a campaign runs only batches of it; only a job whose
// spec could be read binds the worker; every job is answered (a result or an
// error result with its message).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_fields.hpp"
#include "samples.hpp"
#include "worker.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Longer specs are refused unparsed by read_batch_spec (bus::kMaxSpecText); 8 KiB keeps the fuzzer fast.
  if (size > 8192) return 0;
  using cafarm::bus::Job;
  cafarm::fuzz::Fields f(data, size);
  cafarm::bus::JobBatch batch;
  batch.worker_id = "fuzzed-worker";
  const bool foreign = f.flag();
  batch.campaign = f.text(8);
  const std::string bound = f.flag() ? (foreign ? std::string("bound") : batch.campaign) : std::string();
  batch.lease_id = f.next<std::uint64_t>();
  batch.job_time_limit_s = f.next<double>();
  const std::size_t jobs = f.next<std::uint8_t>() % 9;
  for (std::size_t k = 0; k < jobs; ++k) {
    Job job;
    job.job_number = f.next<std::uint64_t>() >> (f.next<std::uint8_t>() % 64);  // small numbers too
    job.encounter_index = f.next<std::uint64_t>() >> (f.next<std::uint8_t>() % 64);
    job.spec = f.next<std::uint8_t>();
    batch.jobs.push_back(job);
  }
  // The rest: spec texts separated by '\n' (a spec's JSON has none after dump()).
  const std::string rest = f.rest();
  for (std::size_t at = 0; at <= rest.size() && batch.specs.size() < 4;) {
    const std::size_t nl = rest.find('\n', at);
    batch.specs.push_back(rest.substr(at, nl == std::string::npos ? std::string::npos : nl - at));
    if (nl == std::string::npos) break;
    at = nl + 1;
  }
  cafarm::farm::BatchIntake intake = cafarm::farm::take_batch(batch, bound);
  if (intake.action != cafarm::farm::BatchIntake::Action::run) {
    if (intake.why.empty()) std::abort();  // a batch not run says why
    return 0;
  }
  if (!bound.empty() && batch.campaign != bound) std::abort();  // a worker of a campaign runs only its batches
  if (!(batch.job_time_limit_s >= cafarm::bus::kMinJobTimeLimitS && batch.job_time_limit_s <= cafarm::bus::kMaxJobTimeLimitS))
    std::abort();
  if (batch.jobs.empty() || intake.specs.size() != batch.specs.size()) std::abort();
  bool readable = false;
  const cafarm::farm::JobRunner nothing = [](const cafarm::JobSpec&) { return cafarm::JobResult{}; };
  for (const Job& job : batch.jobs) {
    if (job.spec >= batch.specs.size()) std::abort();  // refused as a whole by job_batch_problems
    readable = readable || intake.specs[job.spec].spec.has_value();
    const cafarm::bus::Result r = cafarm::farm::run_one(nothing, intake.specs, job);
    if (r.job_number != job.job_number || (!r.ok && r.error.empty()) || !std::isfinite(r.elapsed_s)) std::abort();
  }
  if (intake.binds != readable) std::abort();  // only a job that can run binds the worker
  return 0;
}
