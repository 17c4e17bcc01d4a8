#include "worker.hpp"

#include <chrono>

#include <nlohmann/json.hpp>

#include "core/validation.hpp"
#include "samples.hpp"

namespace cafarm::farm {

static_assert(bus::kMaxSpecText == kMaxJobSpecText, "a sweep's check of its plug-in specs' size (kMaxJobSpecText) must be the worker's bound");

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
}  // namespace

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

BatchIntake take_batch(const bus::JobBatch& batch, const std::string& bound_campaign) {
  BatchIntake intake;
  if (const std::vector<std::string> problems = bus::job_batch_problems(batch); !problems.empty()) {
    intake.action = BatchIntake::Action::ignore;
    intake.why = "ignored a job batch of campaign " + batch.campaign.substr(0, 63) + ": " + joined_messages(problems);
    return intake;
  }
  if (!bound_campaign.empty() && batch.campaign != bound_campaign) {
    // A second coordinator's batch sent before it heard whom this worker works for, or a stranger's:
    // an answer without results hands its jobs back at once (coordinator.cpp handle_results).
    intake.action = BatchIntake::Action::refuse;
    intake.why = "refused a job batch of campaign " + batch.campaign + ": this worker works for campaign " +
                 bound_campaign + " (until it has had no job of it for a while)";
    return intake;
  }
  intake.action = BatchIntake::Action::run;
  intake.specs.reserve(batch.specs.size());
  for (const std::string& text : batch.specs) intake.specs.push_back(read_batch_spec(text));
  // Only a job that can run binds the worker (a batch of unreadable specs gets its error results, nothing more).
  for (const bus::Job& job : batch.jobs)
    intake.binds = intake.binds || (job.spec < intake.specs.size() && intake.specs[job.spec].spec.has_value());
  return intake;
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

}  // namespace cafarm::farm
