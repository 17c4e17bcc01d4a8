// cafarm_rogue: the rogue participant of rogue_participant.hpp as a process of
// its own, for tests that need a second DDS Security identity beside the test
// process's (Cyclone 0.10.2 holds one identity's rights per process).
//
//   cafarm_rogue spy DOMAIN PARTITION [IDENTITY_DIR]
//
// Prints every job batch it can read in PARTITION as one JSON line
// {"worker_id", "campaign", "lease_id", "specs": [spec, ...],
// "jobs": [[number, encounter index, spec index], ...]} on
// stdout, until SIGTERM.
#include <csignal>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "rogue_participant.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc < 4 || argc > 5 || std::string(argv[1]) != "spy") {
    std::cerr << "usage: cafarm_rogue spy DOMAIN PARTITION [IDENTITY_DIR]\n";
    return 2;
  }
  std::signal(SIGTERM, on_signal);
  try {
    const cafarm::bus::Security security = argc == 5 ? cafarm::bus::load_security(argv[4]) : cafarm::bus::Security{};
    cafarm::e2e::JobBatchSpy spy(static_cast<std::uint32_t>(std::stoul(argv[2])), argv[3], security);
    std::cerr << "cafarm_rogue: spying on " << argv[3] << std::endl;
    while (g_stop == 0) {
      for (const cafarm::bus::JobBatch& batch : spy.take(0.05)) {
        nlohmann::json jobs = nlohmann::json::array();
        for (const cafarm::bus::Job& job : batch.jobs) jobs.push_back({job.job_number, job.encounter_index, job.spec});
        std::cout << nlohmann::json{{"worker_id", batch.worker_id}, {"campaign", batch.campaign},
                                    {"lease_id", batch.lease_id}, {"specs", batch.specs}, {"jobs", jobs}}
                         .dump()
                  << std::endl;
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "cafarm_rogue: error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
