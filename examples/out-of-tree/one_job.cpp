// One job of campaign seed 1 in the ideal condition, run through the installed
// cafarm::sim library: prints the canonical result (the text the results
// digest hashes), which must equal what the farm stores for the same job.
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>

#include "evaluation/digest.hpp"
#include "sim/job.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: one_job ENCOUNTER_INDEX LOGIC\n";
    return 2;
  }
  try {
    cafarm::JobSpec spec;
    spec.campaign_seed = 1;
    spec.encounter_index = std::stoull(argv[1]);
    spec.logic = argv[2];
    std::cout << cafarm::canonical_result(cafarm::run_job(spec)) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "one_job: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
