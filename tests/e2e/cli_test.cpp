// End-to-end tests of the command line's contract across commands (issue 27):
// exit statuses (README, "Exit status"), what `run --workers 0` says, the
// coordinator's first jobs (for its ETA), one metric table for `simulate`
// and `report`, `query` on one campaign at a time and its digits,
// `status`'s jobs per worker.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "e2e_support.hpp"
#include "store.hpp"
#include "sweep/sweep.hpp"

namespace {

using cafarm::e2e::CliRun;

CliRun cafarm(const std::string& arguments) { return cafarm::e2e::shell(std::string(CAFARM_BIN) + " " + arguments); }
// The same with stdout alone (shell() adds stderr).
CliRun stdout_of(const std::string& arguments) {
  return cafarm::e2e::shell("{ " + std::string(CAFARM_BIN) + " " + arguments + " 2>/dev/null; }");
}

// Every usage error is 2, whatever CLI11's own code for it is (106 for a
// missing argument, 105 for a failed check, 109 for an extra one, ...).
TEST(CliExit, UsageErrorsExit2InEveryCommand) {
  const CliRun none = cafarm("");
  EXPECT_EQ(none.exit_code, 2) << none.out;
  for (const char* command : {"simulate", "plan", "planner-cases", "bench planner", "trace", "logics", "run",
                              "coordinator", "worker", "resume", "status", "query", "migrate", "merge", "digest",
                              "report"}) {
    const CliRun bad = cafarm(std::string(command) + " --no-such-flag");
    EXPECT_EQ(bad.exit_code, 2) << command << ": " << bad.out;
    // The flag is named, or first the required argument that is missing.
    EXPECT_NE(bad.out.find("Run with --help"), std::string::npos) << command << ": " << bad.out;
  }
  // A required argument missing.
  for (const char* command : {"run", "coordinator", "resume", "status", "query", "migrate", "merge", "digest", "report"}) {
    const CliRun missing = cafarm(command);
    EXPECT_EQ(missing.exit_code, 2) << command << ": " << missing.out;
  }
  // A value out of its range, and flags that cannot go together.
  EXPECT_EQ(cafarm("simulate --encounters 0").exit_code, 2);
  EXPECT_EQ(cafarm("run x.toml --db x.db --workers -1").exit_code, 2);
  EXPECT_EQ(cafarm("simulate --sweep " + std::string(CAFARM_SOURCE_DIR) + "/examples/default.toml --seed 3").exit_code, 2);
  // Help is no error.
  EXPECT_EQ(cafarm("run --help").exit_code, 0);
}

TEST(CliExit, AMissingFileExits2InEveryCommandAndIsNamed) {
  const std::string dir = "/tmp/cafarm-cli-" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const std::string missing = dir + "/nosuch";
  const std::vector<std::string> lines = {
      "simulate --sweep " + missing + ".toml",
      "simulate --plugin " + missing + ".so",
      "planner-cases " + missing + ".toml --out " + dir + "/cases.json",
      "bench planner --cases " + missing + ".json",
      "trace --sweep " + missing + ".toml --encounter 0 --condition c --logic none",
      "trace --db " + missing + ".db --job 0",
      "run " + missing + ".toml --db " + dir + "/new.db",
      "coordinator " + missing + ".toml --db " + dir + "/new.db",
      "worker --dds-config " + missing + ".xml",
      "resume --db " + missing + ".db",
      "status --db " + missing + ".db",
      "query --db " + missing + ".db \"SELECT 1\"",
      "migrate --db " + missing + ".db",
      "merge --db " + dir + "/out.db " + missing + ".db",
      "digest --db " + missing + ".db",
      "report --db " + missing + ".db",
  };
  for (const std::string& line : lines) {
    const CliRun run = cafarm(line);
    EXPECT_EQ(run.exit_code, 2) << line << ": " << run.out;
    EXPECT_NE(run.out.find(missing), std::string::npos) << line << ": " << run.out;
  }
  // Nothing was created for a command that refused its input.
  EXPECT_FALSE(std::filesystem::exists(dir + "/new.db"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.db"));
  std::filesystem::remove_all(dir);
}

TEST(CliRunWorkers, ZeroIsDocumentedAndSaysOnStartThatItWaitsForExternalWorkers) {
  const CliRun help = cafarm("run --help");
  EXPECT_NE(help.out.find("0 starts none"), std::string::npos) << help.out;
  const std::string dir = "/tmp/cafarm-cli-w0-" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  cafarm::e2e::write_file(dir + "/s.toml",
                          "name = \"w0\"\nlogics = [\"none\"]\n[encounters]\ncount = 2\nseed = 1\n"
                          "[[conditions]]\nname = \"cooperative-0\"\n");
  // No worker joins: the coordinator waits; the test stops it after its start-up lines.
  cafarm::e2e::Process p = cafarm::e2e::spawn(
      {CAFARM_BIN, "run", dir + "/s.toml", "--db", dir + "/s.db", "--workers", "0", "--domain", "217", "--farm",
       "w0test", "--progress", "none"},
      dir, "run");
  EXPECT_TRUE(cafarm::e2e::eventually(
      [&] { return p.err().find("waiting for workers") != std::string::npos; }, 30.0))
      << p.err();
  EXPECT_NE(p.err().find("cafarm worker --farm w0test --domain 217"), std::string::npos) << p.err();
  cafarm::e2e::stop(p);
  std::filesystem::remove_all(dir);
}

// The coordinator hands out the first encounter of every (condition, logic)
// first, so the ETA knows each group's cost from the start: with one slow
// worker, group 1's first job (job 30) is among the first two results, not
// after the 30 of group 0.
TEST(CliRunEta, TheCoordinatorRunsEveryGroupsFirstEncounterFirst) {
  const std::string dir = "/tmp/cafarm-cli-probe-" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const std::string db = dir + "/p.db";
  cafarm::e2e::write_file(dir + "/p.toml",
                          "name = \"probe\"\nlogics = [\"none\", \"CAS-30-500\"]\n[encounters]\ncount = 30\nseed = 1\n"
                          "[[conditions]]\nname = \"cooperative-0\"\n");
  cafarm::e2e::Process coordinator = cafarm::e2e::spawn(
      {CAFARM_BIN, "coordinator", dir + "/p.toml", "--db", db, "--domain", "218", "--farm", "probe", "--progress", "none"},
      dir, "coordinator");
  cafarm::e2e::Process worker = cafarm::e2e::spawn(
      {CAFARM_BIN, "worker", "--domain", "218", "--farm", "probe", "--throttle", "0.2", "--quiet"}, dir, "worker");
  auto count = [&](const std::string& where) {
    const CliRun o = stdout_of("query --db " + db + " \"SELECT count(*) FROM results" + where + "\"");
    return o.exit_code == 0 && o.out.size() > 9 ? std::atoi(o.out.c_str() + 9) : -1;  // after "count(*)\n"
  };
  int recorded = 0;
  ASSERT_TRUE(cafarm::e2e::eventually([&] { return (recorded = count("")) >= 2; }, 60.0)) << coordinator.err();
  EXPECT_EQ(count(" WHERE job = 30"), 1) << recorded << " results recorded, job 30 not among them";
  cafarm::e2e::stop(worker);
  cafarm::e2e::stop(coordinator);
  std::filesystem::remove_all(dir);
}

// `simulate` prints the table `report` prints (logic, RR, Pr(NMAC), Wilson
// intervals), byte for byte for the same sweep run through the farm; and
// the farm's digest is the in-process one.
TEST(CliTable, SimulateAndReportPrintOneTable) {
  const std::string dir = "/tmp/cafarm-cli-table-" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  const std::string sweep = dir + "/t.toml";
  cafarm::e2e::write_file(sweep,
                          "name = \"table\"\nlogics = [\"none\", \"CAS-30-500\"]\n[encounters]\ncount = 40\nseed = 5\n"
                          "[[conditions]]\nname = \"cooperative-0\"\n[[conditions]]\nname = \"noisy-1\"\nnoise_level = 1.0\n");
  const CliRun simulated = stdout_of("simulate --sweep " + sweep + " --threads 2 --quiet");
  ASSERT_EQ(simulated.exit_code, 0) << simulated.out;
  for (const char* word : {"logic", "CAS-30-500", "RR [95% CI]", "Pr(NMAC) [95% CI]", "Pr(UA) [95% CI]", "E(err)"})
    EXPECT_NE(simulated.out.find(word), std::string::npos) << word << " in\n" << simulated.out;
  EXPECT_EQ(simulated.out.find("Pr(NM) "), std::string::npos) << simulated.out;
  const CliRun ran = stdout_of("run " + sweep + " --db " + dir + "/t.db --workers 2 --domain 219 --progress none");
  ASSERT_EQ(ran.exit_code, 0) << ran.out;
  EXPECT_EQ(ran.out, simulated.out);
  const CliRun reported = stdout_of("report --db " + dir + "/t.db");
  ASSERT_EQ(reported.exit_code, 0) << reported.out;
  EXPECT_EQ(reported.out, simulated.out);
  EXPECT_EQ(cafarm("digest --db " + dir + "/t.db").out, cafarm("simulate --sweep " + sweep + " --digest --quiet").out);
  // One logic without a sweep: the same table, its one row named by the logic, then Table 4.2's counts.
  const CliRun one = cafarm("simulate --encounters 40 --seed 5 --logic CAS-30-500 --quiet");
  ASSERT_EQ(one.exit_code, 0) << one.out;
  EXPECT_EQ(one.out.rfind(simulated.out.substr(0, simulated.out.find('\n') + 1), 0), 0u) << one.out;
  EXPECT_NE(one.out.find("command-line      CAS-30-500"), std::string::npos) << one.out;
  EXPECT_NE(one.out.find("intruder  turning"), std::string::npos) << one.out;
  std::filesystem::remove_all(dir);
}

// A store of two campaigns of one sweep (2 conditions x 2 logics x 5 encounters),
// every job of the first a CR, of the second every job of logic 1 a CD.
std::string two_campaign_store(const std::string& path) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path + suffix);
  cafarm::Sweep sweep;
  sweep.name = "two";
  sweep.encounter_count = 5;
  sweep.seed = 3;
  cafarm::ConditionSpec a, b;
  a.name = "cooperative-0";
  b.name = "noisy-1";
  b.noise = true;
  b.noise_level = 1.0;
  sweep.conditions = {a, b};
  sweep.logics = {cafarm::SweepLogic{"none", "", {}}, cafarm::SweepLogic{"CAS-30-500", "", {}}};
  cafarm::store::Store store(path, cafarm::store::Store::Mode::create);
  for (int campaign = 0; campaign < 2; ++campaign) {
    const std::int64_t id = store.create_campaign(sweep, {});
    cafarm::store::WriteBatch batch;
    for (std::uint64_t job = 0; job < sweep.job_count(); ++job) {
      cafarm::store::StoredResult r;
      r.job = job;
      r.worker_id = "w";
      r.ok = true;
      r.result.min_horizontal_m = 1000.0;
      if (campaign == 1 && (job / sweep.encounter_count) % 2 == 1) {
        r.result.nmac_unequipped = true;
        r.result.alert = true;
        r.result.conflicts = 1;
        r.result.first_alert_s = 10.0;
        r.result.outcome = cafarm::Outcome::cd;
      }
      batch.results.push_back(r);
    }
    // The worker's own counter lags: its last status (after its 40th job) never came.
    cafarm::store::WorkerRow w;
    w.worker_id = "w";
    w.host = "h";
    w.pid = 1;
    w.state = "left";
    w.jobs_done = campaign == 0 ? 20 : 39;
    batch.workers.push_back(w);
    store.write(id, batch);
    store.mark_finished(id);
  }
  return path;
}

TEST(CliQuery, DefaultsToTheLatestCampaignAndNeverMixesCampaigns) {
  const std::string db = two_campaign_store("/tmp/cafarm-cli-query-" + std::to_string(getpid()) + ".db");
  // The README's example: one campaign's rows, the latest's, not both.
  const CliRun latest = cafarm("query --db " + db + " \"SELECT campaign_id, condition, logic, cd FROM metrics\"");
  ASSERT_EQ(latest.exit_code, 0) << latest.out;
  EXPECT_NE(latest.out.find("2,cooperative-0,CAS-30-500,5\n"), std::string::npos) << latest.out;
  EXPECT_EQ(latest.out.find("\n1,"), std::string::npos) << latest.out;
  EXPECT_NE(latest.out.find("campaign 2 (the latest"), std::string::npos) << latest.out;  // said on stderr
  // Tables too, and a join of a table and a view.
  EXPECT_EQ(stdout_of("query --db " + db + " \"SELECT count(*) FROM results\"").out, "count(*)\n20\n");
  EXPECT_EQ(stdout_of("query --db " + db + " --campaign 1 \"SELECT sum(cd) FROM metrics\"").out,
            "sum(cd)\n0\n");
  EXPECT_EQ(cafarm("query --db " + db + " --all-campaigns \"SELECT count(*) FROM results\"").out, "count(*)\n40\n");
  EXPECT_EQ(cafarm("query --db " + db + " --all-campaigns \"SELECT count(*) FROM metrics\"").out, "count(*)\n8\n");
  // The campaigns table lists every campaign to choose from.
  EXPECT_EQ(stdout_of("query --db " + db + " \"SELECT count(*) FROM campaigns\"").out, "count(*)\n2\n");
  EXPECT_EQ(cafarm("query --db " + db + " --campaign 3 \"SELECT 1\"").exit_code, 1);
  EXPECT_EQ(cafarm("query --db " + db + " --campaign 1 --all-campaigns \"SELECT 1\"").exit_code, 2);
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
}

// After a SIGINT the workers' counters can lag the results (891 against 892
// done): status counts each worker's jobs of the campaign from its results.
TEST(CliStatus, CountsEachWorkersJobsOfTheCampaignFromItsResults) {
  const std::string db = two_campaign_store("/tmp/cafarm-cli-status-" + std::to_string(getpid()) + ".db");
  const CliRun status = cafarm("status --db " + db);
  ASSERT_EQ(status.exit_code, 0) << status.out;
  EXPECT_NE(status.out.find("jobs: 20 total, 20 done, 0 failed"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("  w  host h  pid 1  left  jobs 20 (0 failed)"), std::string::npos) << status.out;
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
}

TEST(CliQuery, PrintsTenSignificantDigitsUnlessExact) {
  const std::string db = two_campaign_store("/tmp/cafarm-cli-digits-" + std::to_string(getpid()) + ".db");
  EXPECT_EQ(stdout_of("query --db " + db + " \"SELECT 0.015 AS x, 1.0 / 3 AS y, 5 AS n\"").out,
            "x,y,n\n0.015,0.3333333333,5\n");
  EXPECT_EQ(stdout_of("query --db " + db + " --exact \"SELECT 0.015 AS x, 1.0 / 3 AS y\"").out,
            "x,y\n0.014999999999999999,0.33333333333333331\n");
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
}

}  // namespace
