// Farm overhead on a real campaign: the same sweep in process (W threads) and
// through the farm (coordinator + W worker processes over loopback DDS + SQLite).
// Prints both wall times and the ratio (target: farm at most 5% slower), and
// the mean time of one job inside run_job in a worker process against in a
// thread of the in-process run (where a difference is the job's own cost, not
// the bus's), and the coordinator's own CPU time (which workers on the same
// cores lose). The default is the whole standard set (3800 encounters): with
// 400 the reactive campaign lasts 0.08 s and the fixed costs decide.
//   farm_overhead [encounters=3800] [workers=2] [logics=CAS-30-500]
// logics: one shorthand name or several separated by commas, in job order
// (e.g. none,CAS-30-500-TP: a cheap group, then a dear one at the end, the
// case where batch sizes must follow each group's own cost for the campaign
// to end without a tail).
#include <chrono>
#include <cstdio>
#include <iostream>

#include "coordinator.hpp"
#include "core/allocator.hpp"
#include "farm_support.hpp"
#include "sim/in_process.hpp"
#include "store.hpp"

int main(int argc, char** argv) {
  using namespace cafarm;
  keep_freed_memory();  // as the cafarm CLI does, so the forked workers are those of `cafarm worker`
  const std::uint64_t encounters = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 3800;
  const int workers = argc > 2 ? std::atoi(argv[2]) : 2;
  const std::string logic_list = argc > 3 ? argv[3] : "CAS-30-500";
  const std::uint32_t domain = 1 + static_cast<std::uint32_t>(getpid() % 200);
  bench::use_loopback_dds();
  Sweep sweep;
  sweep.name = "overhead";
  sweep.encounter_count = encounters;
  sweep.seed = 5;
  sweep.conditions = {ConditionSpec{}};
  for (std::size_t start = 0; start <= logic_list.size();) {
    const std::size_t comma = std::min(logic_list.find(',', start), logic_list.size());
    sweep.logics.push_back(SweepLogic{logic_list.substr(start, comma - start), "", {}});
    start = comma + 1;
  }

  // Farm first (the workers are forked before anything else is created here).
  const auto pids = bench::fork_workers(workers, farm::default_job_runner(), domain);
  const std::string path = bench::temp_db("overhead");
  double farm_s = 0, farm_job_busy_s = 0, farm_tail_s = 0, coordinator_cpu_s = 0;
  std::string farm_digest;
  {
    store::Store s(path, store::Store::Mode::create);
    const std::int64_t id = s.create_campaign(sweep, {});
    farm::CoordinatorOptions o;
    o.bus.domain = domain;
    o.progress = farm::ProgressStyle::none;
    const double cpu0 = bench::process_cpu_s();
    const farm::CampaignSummary summary = farm::run_coordinator(s, id, o);
    coordinator_cpu_s = bench::process_cpu_s() - cpu0;
    farm_s = summary.wall_s - o.settle_s;  // the settle wait is a fixed start-up cost, reported apart
    farm_digest = s.digest(id);
    farm_job_busy_s = summary.job_busy_s;
    farm_tail_s = summary.tail_s;
  }
  bench::stop_workers(pids);
  bench::remove_db(path);

  InProcessOptions in;
  in.threads = workers;
  const auto t0 = std::chrono::steady_clock::now();
  const auto outcomes = run_sweep_in_process(sweep, in);
  const double in_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string in_digest = digest_outcomes(sweep, outcomes);
  double in_job_busy_s = 0;
  for (const JobOutcome& o : outcomes) in_job_busy_s += o.elapsed_s;

  const double ratio = farm_s / in_s;
  const double jobs = static_cast<double>(sweep.job_count());
  std::printf("farm_overhead: %llu jobs (%llu encounters of %s), %d workers/threads\n",
              static_cast<unsigned long long>(sweep.job_count()), static_cast<unsigned long long>(encounters),
              logic_list.c_str(), workers);
  std::printf("farm_overhead: in process %.3f s (%.1f jobs/s), farm %.3f s (+0.5 s settle) (%.1f jobs/s)\n", in_s,
              jobs / in_s, farm_s, jobs / farm_s);
  std::printf("farm_overhead: ratio farm / in-process = %.3f (target <= 1.05): %s\n", ratio,
              ratio <= 1.05 ? "met" : "NOT met");
  std::printf("farm_overhead: one job inside run_job: worker %.3f ms, in process %.3f ms, ratio %.3f\n",
              1e3 * farm_job_busy_s / jobs, 1e3 * in_job_busy_s / jobs, farm_job_busy_s / in_job_busy_s);
  std::printf("farm_overhead: tail (first worker's last result to the end) %.3f s, %.1f %% of the farm's time\n",
              farm_tail_s, 100.0 * farm_tail_s / farm_s);
  // The coordinator's CPU (its threads: the loop, the store writer, its DDS
  // participant's; the settle wait's share is small): with W workers on W
  // cores, time the workers lose to it.
  std::printf("farm_overhead: coordinator CPU %.3f s (%.1f us per job), %.1f %% of %d core%s over the farm's time\n",
              coordinator_cpu_s, 1e6 * coordinator_cpu_s / jobs, 100.0 * coordinator_cpu_s / (workers * farm_s),
              workers, workers == 1 ? "" : "s");
  std::printf("farm_overhead: digests %s\n", farm_digest == in_digest ? "equal" : "DIFFER");
  return farm_digest == in_digest ? 0 : 1;
}
