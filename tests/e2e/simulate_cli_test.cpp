// End-to-end tests of `cafarm simulate` as a user runs it: the real binary,
// its JSON on stdout and its exit code.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "e2e_support.hpp"

namespace {

using cafarm::e2e::CliRun;

CliRun cafarm(const std::string& arguments) { return cafarm::e2e::shell(std::string(CAFARM_BIN) + " " + arguments); }

TEST(SimulateCli, JsonHasTheTable4_2FieldsAndIsIdenticalForEveryThreadCount) {
  const CliRun one = cafarm("simulate --encounters 76 --seed 1 --logic none --threads 1 --json");
  const CliRun three = cafarm("simulate --encounters 76 --seed 1 --logic none --threads 3 --json");
  ASSERT_EQ(one.exit_code, 0) << one.out;
  EXPECT_EQ(one.out, three.out);  // byte-identical
  const nlohmann::json j = nlohmann::json::parse(one.out);
  EXPECT_EQ(j["n"], 76);
  EXPECT_GT(j["nmac"].get<int>(), 0);
  EXPECT_NEAR(j["pr_nmac"].get<double>(), j["nmac"].get<double>() / 76.0, 1e-15);
  ASSERT_EQ(j["pr_nmac_ci95"].size(), 2u);
  EXPECT_LT(j["pr_nmac_ci95"][0].get<double>(), j["pr_nmac"].get<double>());
  for (const char* who : {"host", "intruder"})
    for (const char* key : {"turning", "horizontally_accelerating", "vertically_accelerating", "manoeuvring"})
      EXPECT_TRUE(j[who].contains(key)) << who << "." << key;
}

TEST(SimulateCli, SweepJsonIsIdenticalForEveryThreadCountAndMatchesItsDigest) {
  const std::string sweep = std::string(CAFARM_SOURCE_DIR) + "/examples/thesis/table-4-5.toml";
  // The full sweep is 7600 jobs; the digest run covers it, the JSON run too.
  const CliRun a = cafarm("simulate --sweep " + sweep + " --threads 1 --digest --quiet");
  const CliRun b = cafarm("simulate --sweep " + sweep + " --threads 2 --digest --quiet");
  ASSERT_EQ(a.exit_code, 0) << a.out;
  EXPECT_EQ(a.out, b.out);
  EXPECT_EQ(a.out.size(), 65u);  // 64 hex digits and a newline
  const CliRun json = cafarm("simulate --sweep " + sweep + " --threads 2 --json --quiet");
  ASSERT_EQ(json.exit_code, 0) << json.out;
  const nlohmann::json j = nlohmann::json::parse(json.out);
  ASSERT_EQ(j["results"].size(), 2u);
  for (const auto& row : j["results"])
    for (const char* key : {"condition", "logic", "n", "cr", "cd", "fa", "md", "in", "la", "nmac", "alerts",
                            "necessary_alerts", "rr", "rr_ci95", "pr_nmac", "pr_ua", "pr_sc", "pr_coc", "e_ava",
                            "e_err", "nm_res", "emergencies", "subset_sd"})
      EXPECT_TRUE(row.contains(key)) << key;
}

TEST(SimulateCli, BadArgumentsNameTheFlagAndExitNonZero) {
  const CliRun zero = cafarm("simulate --encounters 0 --json");
  EXPECT_NE(zero.exit_code, 0);
  EXPECT_NE(zero.out.find("--encounters"), std::string::npos) << zero.out;
  const CliRun logic = cafarm("simulate --logic CAS-x --json");
  EXPECT_NE(logic.exit_code, 0);
  EXPECT_NE(logic.out.find("--logic"), std::string::npos) << logic.out;
  EXPECT_NE(logic.out.find("CAS-30-500"), std::string::npos) << logic.out;  // the allowed form
  const CliRun huge = cafarm("simulate --logic CAS-" + std::string(40000, '3') + "-500");
  EXPECT_EQ(huge.exit_code, 1) << "an over-long logic name must be an error, not a crash";
  EXPECT_NE(huge.out.find("allowed at most 128"), std::string::npos) << huge.out.substr(0, 300);
  const CliRun unknown = cafarm("simulat --encounters 3");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.out.find("unknown command 'simulat'"), std::string::npos) << unknown.out;
  EXPECT_NE(unknown.out.find("simulate, plan"), std::string::npos) << unknown.out;
  const CliRun noise = cafarm("simulate --noise-level -1 --json");
  EXPECT_NE(noise.exit_code, 0);
  EXPECT_NE(noise.out.find("--noise-level"), std::string::npos) << noise.out;
  const CliRun both = cafarm("simulate --sweep " + std::string(CAFARM_SOURCE_DIR) + "/examples/default.toml --seed 3");
  EXPECT_NE(both.exit_code, 0);
  EXPECT_NE(both.out.find("--sweep"), std::string::npos) << both.out;
}

// --plugin runs a plug-in logic in process: the test plug-in passes the
// nominal command through, so its results are the unequipped run's, and its
// digest is the same at any thread count (and another under another name:
// the digest covers the labels); a plug-in that refuses its parameters
// stops simulate with the plug-in's message, exit 1.
TEST(SimulateCli, PluginFlagRunsAPluginLogic) {
  const std::string plugin = std::string(CAFARM_TEST_PLUGIN_DIR) + "/libcafarm_test_plugin.so";
  const CliRun none = cafarm("simulate --encounters 30 --logic none --json --quiet");
  const CliRun as_json = cafarm("simulate --encounters 30 --plugin " + plugin + " --json --quiet");
  ASSERT_EQ(none.exit_code, 0) << none.out;
  ASSERT_EQ(as_json.exit_code, 0) << as_json.out;
  nlohmann::json unequipped = nlohmann::json::parse(none.out), passed = nlohmann::json::parse(as_json.out);
  EXPECT_EQ(passed["logic"], "libcafarm_test_plugin");  // the file's name
  unequipped.erase("logic");
  passed.erase("logic");
  EXPECT_EQ(passed, unequipped);
  const CliRun one = cafarm("simulate --encounters 30 --plugin " + plugin + " --digest --quiet");
  const CliRun two = cafarm("simulate --encounters 30 --plugin " + plugin + " --threads 2 --digest --quiet");
  const CliRun named = cafarm("simulate --encounters 30 --plugin " + plugin + " --logic pass --digest --quiet");
  ASSERT_EQ(one.exit_code, 0) << one.out;
  EXPECT_EQ(two.out, one.out);
  EXPECT_NE(named.out, one.out);
  // ... and the command it returns is the one flown: 2 m/s more climb than the nominal from the
  // first update on takes every job's host above its unequipped route (issue 32: a pass-through
  // equal to `none` would pass if the adapter ignored the plug-in's command).
  const std::string results = ::testing::TempDir() + "/cafarm-plugin-climb-" + std::to_string(getpid()) + ".jsonl";
  const CliRun climb = cafarm("simulate --encounters 5 --plugin " + plugin +
                              " --plugin-parameters '{\"climb_mps\":2}' --results " + results + " --digest --quiet");
  ASSERT_EQ(climb.exit_code, 0) << climb.out;
  EXPECT_NE(climb.out, cafarm("simulate --encounters 5 --logic none --digest --quiet").out);
  std::ifstream lines(results);
  int jobs = 0;
  for (std::string line; std::getline(lines, line); ++jobs) {
    const nlohmann::json job = nlohmann::json::parse(line);
    EXPECT_EQ(job.at("result").at("alert"), true) << line;
    EXPECT_EQ(job.at("result").at("first_alert_s"), 0.0) << line;
    // Over the whole run the host is, on average, 2 m/s x half the run above its route, less the
    // autopilot's lag: more than 30 m; and never more than 2 m/s x the run away from it.
    const nlohmann::json& d = job.at("route_deviation");
    EXPECT_GT(d.at("mean_vertical_m").get<double>(), 30.0) << line;
    EXPECT_LE(d.at("max_m").get<double>(), 2.0 * 80.0) << line;
  }
  EXPECT_EQ(jobs, 5);
  std::filesystem::remove(results);
  const CliRun refused = cafarm("simulate --encounters 3 --plugin " + plugin + " --plugin-parameters '{\"refuse\":true}'");
  EXPECT_EQ(refused.exit_code, 1) << refused.out;
  EXPECT_NE(refused.out.find("create() refused the parameters {\"refuse\":true}: parameter 'refuse' is true"),
            std::string::npos)
      << refused.out;
  const CliRun builtin = cafarm("simulate --encounters 3 --plugin " + plugin + " --logic CAS-30-500");
  EXPECT_EQ(builtin.exit_code, 1) << builtin.out;
  EXPECT_NE(builtin.out.find("\"CAS-30-500\" is a built-in logic's name"), std::string::npos) << builtin.out;
}

}  // namespace

namespace {

// `cafarm logics` (issue 11): the kinds, a kind's parameters from the registry, a shorthand resolved.
TEST(LogicsCli, ListsKindsParametersAndResolvedShorthands) {
  const CliRun kinds = cafarm("logics");
  ASSERT_EQ(kinds.exit_code, 0) << kinds.out;
  for (const char* kind : {"none", "baseline", "deliberative", "plugin"})
    EXPECT_NE(kinds.out.find(std::string(kind) + "\t"), std::string::npos) << kind;
  const CliRun deliberative = cafarm("logics --kind deliberative");
  ASSERT_EQ(deliberative.exit_code, 0) << deliberative.out;
  EXPECT_NE(deliberative.out.find("| `planner.separation_vertical_ft` | ft | 100 | [1, 300000] |"), std::string::npos)
      << deliberative.out.substr(0, 400);
  EXPECT_NE(deliberative.out.find("| `update_rate_hz` | Hz | 2 |"), std::string::npos);
  const CliRun table = cafarm("logics --name CAS-30-500-TPX");
  ASSERT_EQ(table.exit_code, 0) << table.out;
  EXPECT_NE(table.out.find("[[logics]]\nname = \"CAS-30-500-TPX\"\nkind = \"deliberative\"\n"), std::string::npos)
      << table.out;
  EXPECT_NE(table.out.find("\nplanner.separation_vertical_ft = 100  # ft\n"), std::string::npos) << table.out;
  const CliRun tpx = cafarm("logics --name CAS-30-500-TPX --json");
  ASSERT_EQ(tpx.exit_code, 0) << tpx.out;
  const nlohmann::json j = nlohmann::json::parse(tpx.out);
  EXPECT_EQ(j.at("kind"), "deliberative");
  EXPECT_EQ(j.at("parameters").at("improvements.reactive_candidate"), true);
  EXPECT_NE(cafarm("logics --kind magic").exit_code, 0);
  const CliRun bad = cafarm("logics --name CAS-30");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.out.find("--name"), std::string::npos) << bad.out;
}

// A refused [[logics]] table: a message naming the key and its range, non-zero exit, no store.
TEST(LogicsCli, RefusedTableLeavesNoStore) {
  const std::string dir = ::testing::TempDir() + "/cafarm-logics-cli";
  std::filesystem::create_directories(dir);
  const std::string sweep = dir + "/bad.toml", db = dir + "/bad.db";
  std::filesystem::remove(db);
  {
    std::ofstream out(sweep);
    out << "name = \"bad\"\n[encounters]\ncount = 5\nseed = 1\n[[conditions]]\nname = \"c\"\n"
           "[[logics]]\nname = \"TP-H\"\nkind = \"deliberative\"\nplanner.separation_vertical_ft = 0.5\n";
  }
  for (const std::string& command : {"simulate --sweep " + sweep, "run " + sweep + " --db " + db + " --workers 1"}) {
    const CliRun run = cafarm(command);
    EXPECT_EQ(run.exit_code, 1) << command << ": " << run.out;
    EXPECT_NE(run.out.find("logics[0].planner.separation_vertical_ft = 0.5: allowed [1, 300000] ft"), std::string::npos)
        << command << ": " << run.out;
  }
  EXPECT_FALSE(std::filesystem::exists(db));
}

}  // namespace

namespace {

std::string scratch_dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/cafarm-" + name + "-" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Issue 26, item 8: `simulate` streams the jobs, so a sweep of the most jobs
// a sweep may have (5 x 10^7) runs in flat memory. It held every outcome
// (8.6 GB within 60 s); under this 2 GB address-space limit it could not
// start at all. After 5 s of running its peak RSS is far below that.
TEST(SimulateCli, ASweepOfTheMostJobsRunsInFlatMemory) {
  const std::string dir = scratch_dir("huge");
  const std::string sweep = dir + "/huge.toml";
  {
    std::ofstream out(sweep);
    out << "name = \"huge\"\nlogics = [\"none\"]\n[encounters]\ncount = 10000000\nseed = 1\n";
    for (int c = 0; c < 5; ++c) out << "[[conditions]]\nname = \"c" << c << "\"\n";
  }
  cafarm::e2e::Process p = cafarm::e2e::spawn(
      {"prlimit", "--as=2000000000", CAFARM_BIN, "simulate", "--sweep", sweep, "--digest", "--quiet", "--threads", "2"},
      dir, "huge");
  std::this_thread::sleep_for(std::chrono::seconds(5));
  const std::string status = cafarm::e2e::read_file("/proc/" + std::to_string(p.pid) + "/status");
  const auto at = status.find("VmHWM:");
  const bool running = at != std::string::npos && waitpid(p.pid, nullptr, WNOHANG) == 0;
  const long peak_kb = running ? std::stol(status.substr(at + 6)) : -1;
  kill(p.pid, SIGKILL);
  waitpid(p.pid, nullptr, 0);
  ASSERT_TRUE(running) << "simulate of 5 x 10^7 jobs stopped: " << cafarm::e2e::read_file(p.err_path);
  EXPECT_LT(peak_kb, 300 * 1024) << "peak RSS " << peak_kb << " kB";
}

// Issue 26, item 8: a store that is not a regular file (a FIFO, whose header
// read waited for a writer for ever) is refused naming it; merge leaves no output.
TEST(StoreCli, AFifoOrADirectoryIsRefusedAsAStoreNamingIt) {
  const std::string dir = scratch_dir("fifo");
  const std::string fifo = dir + "/part.db", out = dir + "/out.db";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& command : {"merge --db " + out + " " + fifo, "status --db " + fifo}) {
    const CliRun r = cafarm::e2e::shell("timeout 30 " + std::string(CAFARM_BIN) + " " + command + " 2>&1");
    EXPECT_NE(r.exit_code, 0) << command;
    EXPECT_NE(r.exit_code, 124) << command << ": hung";
    EXPECT_NE(r.out.find(": not a regular file (a "), std::string::npos) << command << ": " << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  // A directory as --db of a command that reads a store is a usage error (exit 2, README) naming it.
  const CliRun r = cafarm::e2e::shell("timeout 30 " + std::string(CAFARM_BIN) + " digest --db " + dir + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("directory: " + dir), std::string::npos) << r.out;
}

// Issue 26, item 8: names with terminal escape sequences are printed escaped
// by `simulate` (its table and a failed job's error), never raw; JSON keeps them as they are.
TEST(SimulateCli, ControlCharactersInNamesAreEscapedInTheTable) {
  const std::string dir = scratch_dir("escape");
  const std::string sweep = dir + "/escape.toml";
  {
    std::ofstream out(sweep);
    out << "name = \"escape\"\nlogics = [\"none\", {name = \"l\\u001b]0;title\\u0007\\u009b2J\", kind = \"none\"}]\n"
           "[encounters]\ncount = 2\nseed = 1\n[[conditions]]\nname = \"c\\u001b[2J\\r\"\n";
  }
  const CliRun table = cafarm("simulate --sweep " + sweep + " --quiet");
  ASSERT_EQ(table.exit_code, 0) << table.out;
  EXPECT_EQ(table.out.find('\x1b'), std::string::npos) << table.out;
  EXPECT_EQ(table.out.find('\r'), std::string::npos) << table.out;
  EXPECT_EQ(table.out.find("\xc2\x9b"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("c\\e[2J\\r"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("l\\e]0;title\\x07\\u009b2J"), std::string::npos) << table.out;
  const CliRun json = cafarm("simulate --sweep " + sweep + " --quiet --json");
  ASSERT_EQ(json.exit_code, 0) << json.out;
  EXPECT_EQ(nlohmann::json::parse(json.out)["results"][0]["condition"], "c\x1b[2J\r");
}

}  // namespace
