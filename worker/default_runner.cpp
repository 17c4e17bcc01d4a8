#include "worker.hpp"

#include <stdexcept>
#include <string>

namespace cafarm::farm {

JobRunner default_job_runner() {
  return [](const JobSpec& spec) { return run_job(spec); };
}

void check_can_run_jobs(const JobRunner& runner) {
  for (const char* logic : {"CAS-30-500", "CAS-30-500-TP"}) {
    JobSpec spec;  // encounter 0 of seed 1, ideal condition: it alerts, so the logic and its planner run
    spec.logic = logic;
    try {
      runner(spec);
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("worker self-check: a test job (encounter 0, seed 1, ") + logic +
                               ") failed: " + e.what() + "; this worker does not join the domain");
    }
  }
}

}  // namespace cafarm::farm
