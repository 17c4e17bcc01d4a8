// Farm throughput with trivial jobs: coordinator, W worker processes and the
// SQLite store on loopback DDS, no simulation. Prints jobs per second and the
// coordinator's CPU per result. Target (issue 14): >= 100,000 jobs/s at
// 500,000 jobs on 2 cores (it was 5000 before protocol 4).
//   farm_throughput [jobs=50000] [workers=2]
#include <chrono>
#include <cstdio>
#include <iostream>

#include "coordinator.hpp"
#include "farm_support.hpp"
#include "store.hpp"

int main(int argc, char** argv) {
  using namespace cafarm;
  const std::uint64_t jobs = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 50000;
  const int workers = argc > 2 ? std::atoi(argv[2]) : 2;
  const std::uint32_t domain = 1 + static_cast<std::uint32_t>(getpid() % 200);
  bench::use_loopback_dds();
  // A trivial job: a fixed result derived from the index (no simulation).
  const farm::JobRunner trivial = [](const JobSpec& spec) {
    JobResult r;
    r.outcome = spec.encounter_index % 3 == 0 ? Outcome::md : Outcome::cr;
    r.nmac = r.nmac_unequipped = r.outcome == Outcome::md;
    r.min_horizontal_m = static_cast<double>(spec.encounter_index);
    return r;
  };
  const auto pids = bench::fork_workers(workers, trivial, domain);
  Sweep sweep;
  sweep.name = "throughput";
  sweep.encounter_count = jobs;
  sweep.seed = 1;
  sweep.conditions = {ConditionSpec{}};
  sweep.logics = {SweepLogic{"none", "", {}}};
  const std::string path = bench::temp_db("throughput");
  double rate = 0;
  {
    store::Store s(path, store::Store::Mode::create);
    const auto t0 = std::chrono::steady_clock::now();
    const std::int64_t id = s.create_campaign(sweep, {});
    const double expand_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    farm::CoordinatorOptions o;
    o.bus.domain = domain;
    o.progress = farm::ProgressStyle::none;
    const double cpu0_s = bench::process_cpu_s();
    const farm::CampaignSummary summary = farm::run_coordinator(s, id, o);
    const double coordinator_cpu_s = bench::process_cpu_s() - cpu0_s;
    // Time from the first assignment (after the settle time) to the last stored result.
    const double run_s = summary.wall_s - o.settle_s;
    rate = static_cast<double>(summary.done) / run_s;
    std::printf("farm_throughput: %llu trivial jobs, %d workers: expansion %.2f s, campaign %.2f s (+%.1f s settle)\n",
                static_cast<unsigned long long>(summary.done), workers, expand_s, run_s, o.settle_s);
    std::printf("farm_throughput: %.0f jobs/s through coordinator, workers and SQLite (target >= 100000): %s\n", rate,
                rate >= 100000 ? "met" : "NOT met");
    // CPU time is steadier than wall time on a shared VM, and says how many results one coordinator core takes.
    std::printf("farm_throughput: coordinator process CPU %.2f s (all its threads), %.1f us per result: "
                "one coordinator core takes about %.0f results/s\n",
                coordinator_cpu_s, 1e6 * coordinator_cpu_s / static_cast<double>(summary.done),
                static_cast<double>(summary.done) / coordinator_cpu_s);
    std::printf("farm_throughput: coordinator peak RSS %.1f MB (the process also expanded the campaign)\n",
                bench::peak_rss_mb());
    std::printf("farm_throughput: duplicates %llu, rejected %llu, re-issued %llu\n",
                static_cast<unsigned long long>(summary.duplicates), static_cast<unsigned long long>(summary.rejected),
                static_cast<unsigned long long>(summary.reissued));
  }
  bench::stop_workers(pids);
  bench::remove_db(path);
  return 0;
}
