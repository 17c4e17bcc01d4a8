// End-to-end tests of plug-in logics in the farm (docs/plugins.md): real
// `cafarm run`, `coordinator` and `worker` processes over loopback DDS, a real
// SQLite store, the C test plug-in of tests/plugins/.
#include <sys/stat.h>
#include <unistd.h>

#include <deque>
#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "e2e_support.hpp"
#include "evaluation/digest.hpp"
#include "logic/plugin/plugin_logic.hpp"
#include "sim/job.hpp"
#include "store.hpp"

namespace cafarm::e2e {
namespace {

const std::string kPlugin = CAFARM_TEST_PLUGIN_DIR "/libcafarm_test_plugin.so";

class PluginE2E : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("CYCLONEDDS_URI", "file://" CAFARM_LOOPBACK_XML, 1);
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = "/tmp/cafarm-e2e-" + std::to_string(getpid()) + "-" + info->name();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    domain_ = std::to_string(test_domain());  // e2e_support.hpp: one per test of the binary
  }
  void TearDown() override {
    for (Process& p : background_)
      if (p.pid > 0) {
        kill(p.pid, SIGKILL);
        wait_exit(p, 5.0);
      }
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  std::vector<std::string> cafarm(std::vector<std::string> args) const {
    args.insert(args.begin(), CAFARM_BIN);
    if (args[1] != "simulate" && args[1] != "query" && args[1] != "status") {
      args.push_back("--domain");
      args.push_back(domain_);
    }
    return args;
  }
  Process& start(std::vector<std::string> args, const std::string& tag) {
    background_.push_back(spawn(cafarm(std::move(args)), dir_, tag));
    return background_.back();
  }
  Outcome cmd(std::vector<std::string> args, double timeout_s = 150.0) { return run(cafarm(std::move(args)), dir_, timeout_s); }
  // Column 0 of every row of a query through `cafarm query` (CSV, header dropped).
  std::vector<std::string> column(const std::string& db, const std::string& sql) {
    const Outcome o = cmd({"query", "--db", db, sql});
    EXPECT_EQ(o.status, 0) << o.err;
    std::vector<std::string> rows;
    std::istringstream in(o.out);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) rows.push_back(line);
    return rows;
  }
  // A sweep of 20 encounters (seed 11) with one plug-in logic and these parameters (TOML lines).
  std::string sweep(const std::string& name, const std::string& plugin, const std::string& parameters) {
    const std::string file = path(name + ".toml");
    write_file(file, "name = \"" + name + "\"\n[encounters]\ncount = 20\nseed = 11\n[[conditions]]\nname = \"cooperative-0\"\n"
                     "[[logics]]\nname = \"test-plugin\"\nkind = \"plugin\"\npath = \"" + plugin + "\"\n[logics.parameters]\n" +
                     parameters);
    return file;
  }
  // The jobs of the test plug-in's crash set `crash` (TOML lines), listed in
  // process with crash_as_error, and every other job's canonical result.
  struct CrashSet {
    std::set<std::string> jobs;
    std::map<std::string, std::string> expected;  // job -> canonical result
  };
  CrashSet list_crash_set(const std::string& crash) {
    const std::string listing = sweep("listing", kPlugin, crash + "crash_as_error = true\n");
    const Outcome simulated = cmd({"simulate", "--sweep", listing, "--results", path("listing.jsonl"), "--quiet", "--digest"});
    EXPECT_EQ(simulated.status, 3) << simulated.err;
    CrashSet set;
    std::istringstream lines(read_file(path("listing.jsonl")));
    for (std::string line; std::getline(lines, line);) {
      const nlohmann::json j = nlohmann::json::parse(line);
      const std::string job = std::to_string(j.at("job").get<int>());
      if (j.contains("error")) {
        EXPECT_NE(j["error"].get<std::string>().find("would crash"), std::string::npos) << line;
        set.jobs.insert(job);
      } else {
        set.expected[job] = canonical_result(j.at("result").get<JobResult>());
      }
    }
    return set;
  }
  // Every job of `db` outside `set.jobs` is done with its in-process result.
  void expect_the_rest_done_as_in_process(const std::string& db, const CrashSet& set) {
    const std::vector<std::string> jobs = column(db, "SELECT job FROM results WHERE error IS NULL ORDER BY job");
    ASSERT_EQ(jobs.size(), 20 - set.jobs.size());
    const store::Store stored(db, store::Store::Mode::read_only);
    const std::int64_t id = *stored.latest_campaign();
    for (const std::string& job : jobs) {
      const auto r = stored.stored_result(id, std::stoull(job));
      ASSERT_TRUE(r.has_value() && r->ok) << "job " << job;
      EXPECT_EQ(canonical_result(r->result), set.expected.at(job)) << "job " << job;
    }
  }
  std::string dir_, domain_;
  std::deque<Process> background_;
};

// A plug-in that segfaults its worker on some encounters: each such job is
// re-issued to another worker (run replaces its crashed local workers) and,
// after max_attempts (3) crashes, recorded as failed with the reason; every
// other job completes with the result the same plug-in gives in process, and
// the campaign exits 3 saying what failed.
TEST_F(PluginE2E, ASegfaultingPluginFailsItsJobsAfterThreeCrashesAndTheRestCompletes) {
  const std::string crash = "crash_modulus = 6\ncrash_residue = 1\n";
  // The same plug-in, told to fail where it would crash, lists those jobs in process.
  const CrashSet crashing = list_crash_set(crash);
  ASSERT_EQ(crashing.jobs.size(), 2u) << "the test plug-in's crash set for seed 11 changed";

  const std::string s = sweep("crash", kPlugin, crash);
  const std::string db = path("crash.db");
  const Outcome o = cmd({"run", s, "--db", db, "--workers", "2", "--progress", "log"}, 170.0);
  EXPECT_EQ(o.status, 3) << o.err;
  EXPECT_NE(o.err.find("finished with 2 failed job(s) of 20"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("died of signal 11"), std::string::npos) << o.err;
  const std::vector<std::string> failed = column(db, "SELECT job FROM jobs WHERE state = 'failed' ORDER BY job");
  EXPECT_EQ(std::set<std::string>(failed.begin(), failed.end()), crashing.jobs);
  for (const std::string& error : column(db, "SELECT error FROM results WHERE error IS NOT NULL"))
    EXPECT_NE(error.find("the worker running it was lost 3 times (a crash or a cut link each time): recorded as failed "
                         "after 3 attempts"),
              std::string::npos)
        << error;
  // Every other job: done, with the in-process result.
  expect_the_rest_done_as_in_process(db, crashing);
  const Outcome status = cmd({"status", "--db", db});
  EXPECT_NE(status.out.find("was lost 3 times"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("\"plugin\":{\"parameters\":{\"crash_modulus\":6,\"crash_residue\":1}"), std::string::npos)
      << status.out;
}

// Issue 26, item 5: a plug-in that never returns on some encounters (at 100 %
// of a core, as a plug-in's endless loop does). Each such job passes its time
// limit (--job-timeout 12); its worker answers it "timed out after 12 s" and
// stops itself, `run` starts another in its place, the job goes to another
// worker, and after max_attempts (3) it is recorded as failed with that
// reason; every other job completes with the in-process result, and the
// campaign ends with exit 3 (finished with failed jobs). 12 s is longer than
// the lease of a replacement, on probation (10 s): its answer comes after its
// lease expired and counts all the same. (Before: 40 of 200 done after 150 s,
// both workers at 100 %, nothing recorded, until SIGINT.)
TEST_F(PluginE2E, AJobThatNeverReturnsTimesOutOnThreeWorkersAndIsRecordedAsFailed) {
  const std::string crash = "crash_modulus = 6\ncrash_residue = 1\n";
  const CrashSet hanging = list_crash_set(crash);
  ASSERT_EQ(hanging.jobs.size(), 2u) << "the test plug-in's crash set for seed 11 changed";
  const std::string s = sweep("hang", kPlugin, crash + "crash_as_hang = true\n");
  const std::string db = path("hang.db");
  const Outcome o = cmd({"run", s, "--db", db, "--workers", "2", "--progress", "log", "--job-timeout", "12"}, 170.0);
  EXPECT_EQ(o.status, 3) << o.err;
  EXPECT_NE(o.err.find("finished with 2 failed job(s) of 20"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("stopped itself: a job passed its time limit; starting another"), std::string::npos) << o.err;
  const std::vector<std::string> failed = column(db, "SELECT job FROM jobs WHERE state = 'failed' ORDER BY job");
  EXPECT_EQ(std::set<std::string>(failed.begin(), failed.end()), hanging.jobs);
  for (const std::string& error : column(db, "SELECT error FROM results WHERE error IS NOT NULL")) {
    EXPECT_NE(error.find("timed out after 12 s"), std::string::npos) << error;
    EXPECT_NE(error.find("(failed on 3 workers: "), std::string::npos) << error;
  }
  expect_the_rest_done_as_in_process(db, hanging);
}

// The coordinator pins the plug-in's SHA-256 in the campaign (every job spec);
// workers whose file is another build fail each job saying expected and found
// hashes, so no result of that build is stored.
TEST_F(PluginE2E, WorkersWithAnotherBuildOfThePluginFailEveryJobNamingBothHashes) {
  const std::string copy = path("plugin.so");
  std::filesystem::copy_file(kPlugin, copy);
  const std::string pinned = file_sha256(copy);
  const std::string s = sweep("mismatch", copy, "");
  const std::string db = path("mismatch.db");
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  // The campaign (and its pinned hash) is in the store once the coordinator logs its start.
  ASSERT_TRUE(eventually([&] { return coordinator.err().find("campaign 1 'mismatch'") != std::string::npos; }, 60.0))
      << coordinator.err();
  // Another build at the same path on the workers' host: renamed over it, as install(1) does.
  std::filesystem::copy_file(kPlugin, path("other.so"));
  {
    std::ofstream other(path("other.so"), std::ios::app);
    other << "another build";
  }
  std::filesystem::rename(path("other.so"), copy);
  const std::string found = file_sha256(copy);
  ASSERT_NE(found, pinned);
  for (int i = 0; i < 2; ++i) start({"worker", "--id", "w" + std::to_string(i), "--plugin-dir", dir_}, "worker");
  EXPECT_EQ(wait_exit(coordinator, 150.0), 3) << coordinator.err();
  EXPECT_EQ(column(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"), std::vector<std::string>{"20"});
  std::string says = "SHA-256 mismatch: the campaign expects ";
  says.append(pinned).append(", this host's file has ").append(found);
  for (const std::string& error : column(db, "SELECT error FROM results"))
    EXPECT_NE(error.find(says), std::string::npos) << error;
  EXPECT_NE(read_file(path("mismatch.toml")).find("test-plugin"), std::string::npos);
  const std::vector<std::string> stored = column(db, "SELECT sweep_json FROM campaigns");
  ASSERT_EQ(stored.size(), 1u);
  EXPECT_NE(stored[0].find(pinned), std::string::npos) << "the campaign records the pinned hash: " << stored[0];
}

// The only worker fails every job (slowly: one job per batch) and is
// quarantined with jobs still pending: instead of waiting for ever, the
// coordinator records them as failed after 10 s, naming the worker's error.
TEST_F(PluginE2E, JobsLeftWhenEveryWorkerIsQuarantinedAreRecordedAsFailed) {
  const std::string s = sweep("quarantined", kPlugin, "fail_slowly_s = 0.1\n");
  const std::string db = path("quarantined.db");
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  start({"worker", "--id", "only", "--plugin-dir", CAFARM_TEST_PLUGIN_DIR}, "worker");
  EXPECT_EQ(wait_exit(coordinator, 120.0), 3) << coordinator.err();
  EXPECT_NE(coordinator.err().find("worker only quarantined for this campaign"), std::string::npos) << coordinator.err();
  EXPECT_NE(coordinator.err().find("every worker on the domain is quarantined"), std::string::npos) << coordinator.err();
  EXPECT_EQ(column(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"), std::vector<std::string>{"20"});
  const std::vector<std::string> left = column(
      db, "SELECT count(*) FROM results WHERE error LIKE 'no worker could run it: every worker on the domain was "
          "quarantined for this campaign (only: %failing slowly as asked%'");
  ASSERT_EQ(left.size(), 1u);
  EXPECT_GT(std::stoi(left[0]), 0) << "no job was left to the quarantine rule";
}

// Issue 26, item 3: a worker loads plug-ins only from the directories it was
// started with (--plugin-dir), the job's path resolved first. The sweep names
// a symbolic link in one directory to a file in another: the worker of the
// first directory fails its jobs naming the rule, without loading anything
// (no copy of a plug-in in its memory map); the worker of the second runs
// every job, with the in-process results.
TEST_F(PluginE2E, AWorkerLoadsPluginsOnlyFromItsPluginDirectories) {
  const std::string shipped = path("shipped"), linked = path("linked");
  std::filesystem::create_directories(shipped);
  std::filesystem::create_directories(linked);
  std::filesystem::copy_file(kPlugin, shipped + "/p.so");
  std::filesystem::create_symlink(shipped + "/p.so", linked + "/p.so");
  const std::string s = sweep("dirs", linked + "/p.so", "");
  const Outcome simulated = cmd({"simulate", "--sweep", s, "--digest", "--quiet"});
  ASSERT_EQ(simulated.status, 0) << simulated.err;
  const std::string db = path("dirs.db");
  Process& coordinator = start({"coordinator", s, "--db", db, "--progress", "log"}, "coordinator");
  ASSERT_TRUE(eventually([&] { return coordinator.err().find("campaign 1 'dirs'") != std::string::npos; }, 60.0))
      << coordinator.err();
  // The worker that may load it first, slowed so that jobs are left for the other (results are unchanged).
  start({"worker", "--id", "inside", "--plugin-dir", shipped, "--throttle", "0.3"}, "inside");
  ASSERT_TRUE(eventually([&] { return coordinator.err().find("worker inside joined") != std::string::npos; }, 60.0))
      << coordinator.err();
  Process& outside = start({"worker", "--id", "outside", "--plugin-dir", linked}, "outside");
  ASSERT_TRUE(eventually([&] { return coordinator.err().find("failed on outside") != std::string::npos; }, 60.0))
      << coordinator.err();
  EXPECT_EQ(wait_exit(coordinator, 150.0), 0) << coordinator.err();
  EXPECT_NE(coordinator.err().find("is not in a plug-in directory of this worker (this worker loads plug-ins only "
                                   "from the directories it was started with, --plugin-dir: " +
                                   std::filesystem::canonical(linked).string()),
            std::string::npos)
      << coordinator.err();
  EXPECT_EQ(read_file("/proc/" + std::to_string(outside.pid) + "/maps").find("cafarm-plugin"), std::string::npos)
      << "the refusing worker loaded a plug-in";
  EXPECT_EQ(column(db, "SELECT count(*) FROM results WHERE error IS NULL AND worker_id = 'inside'"),
            std::vector<std::string>{"20"});
  // Every job the refusing worker was given, it failed.
  EXPECT_EQ(column(db, "SELECT jobs_failed > 0 AND jobs_failed = jobs_done FROM workers WHERE worker_id = 'outside'"),
            std::vector<std::string>{"1"});
  const store::Store stored(db, store::Store::Mode::read_only);
  EXPECT_TRUE(stored.inconsistencies(1).empty());
  EXPECT_EQ(stored.digest(1) + "\n", simulated.out);
}

// A plug-in that cannot be loaded (another ABI version, no entry symbol) or
// refuses its parameters is refused before the campaign starts: `run` and
// `coordinator` exit 1 with the message and create no store.
TEST_F(PluginE2E, ABrokenPluginIsRefusedBeforeTheCampaignStarts) {
  const std::string dir = CAFARM_TEST_PLUGIN_DIR;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {sweep("abi", dir + "/libcafarm_test_plugin_abi99.so", ""), "built against plug-in ABI version 99"},
      {sweep("entry", dir + "/libcafarm_test_plugin_no_entry.so", ""), "missing symbol cafarm_logic_plugin_entry"},
      {sweep("refuse", kPlugin, "refuse = true\n"), "create() refused the parameters {\"refuse\":true}"},
      {sweep("missing", path("nowhere.so"), ""), "nowhere.so: cannot read the file"}};
  for (const auto& [file, says] : cases) {
    for (const std::string command : {"run", "coordinator"}) {
      const std::string db = path(command + ".db");
      std::vector<std::string> args = {command, file, "--db", db};
      if (command == "run") args.insert(args.end(), {"--workers", "1"});
      const Outcome o = cmd(args, 60.0);
      EXPECT_EQ(o.status, 1) << command << " " << file << ": " << o.err;
      EXPECT_NE(o.err.find("logic 'test-plugin': plug-in "), std::string::npos) << o.err;
      EXPECT_NE(o.err.find(says), std::string::npos) << o.err;
      EXPECT_FALSE(std::filesystem::exists(db)) << command << " created a store for a refused sweep";
    }
  }
}

}  // namespace
}  // namespace cafarm::e2e
