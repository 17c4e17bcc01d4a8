// Unit tests of plug-in logics (logic/plugin/, sweep/plugin_logic.cpp) with the
// C test plug-in of tests/plugins/test_logic_plugin.c and its broken builds.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <cafarm/logic_plugin.h>
#include <cafarm/logic_plugin_parameters.h>

#include "evaluation/digest.hpp"
#include "logic/plugin/plugin_logic.hpp"
#include "sim/encounter_run.hpp"
#include "sim/job.hpp"
#include "sweep/plugin_logic.hpp"
#include "sweep/sweep.hpp"

namespace cafarm {
namespace {

const std::string kPluginDir = CAFARM_TEST_PLUGIN_DIR;
const std::string kPlugin = kPluginDir + "/libcafarm_test_plugin.so";

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

JobSpec plugin_job(std::uint64_t encounter, const std::string& parameters_json = "{}") {
  JobSpec spec;
  spec.encounter_index = encounter;
  spec.logic = "test-plugin";
  spec.plugin = PluginSpec{kPlugin, file_sha256(kPlugin), parameters_json};
  return spec;
}

// A scratch directory of this test process, removed at its exit.
const std::filesystem::path kScratch =
    std::filesystem::temp_directory_path() / ("cafarm-plugin-test-" + std::to_string(getpid()));
struct RemoveScratch {
  ~RemoveScratch() {
    std::error_code ignored;
    std::filesystem::remove_all(kScratch, ignored);
  }
} remove_scratch;
std::filesystem::path scratch(const std::string& name) {
  std::filesystem::create_directories(kScratch);
  return kScratch / name;
}

TEST(FileSha256, IsTheSha256OfTheBytes) {
  const auto path = scratch("abc.txt");
  std::ofstream(path) << "abc";
  EXPECT_EQ(file_sha256(path.string()), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_NE(error_of([] { file_sha256("/nonexistent/x.so"); }).find("cannot read the file"), std::string::npos);
}

// The adapter hands the C plug-in everything and takes its command back: a
// plug-in that passes the nominal command through flies the unequipped run.
TEST(PluginLogic, APassThroughPluginGivesTheUnequippedResult) {
  for (std::uint64_t e : {0u, 3u, 11u}) {
    JobSpec none;
    none.encounter_index = e;
    EXPECT_EQ(canonical_result(run_job(plugin_job(e))), canonical_result(run_job(none))) << "encounter " << e;
  }
  // ... at another update period too.
  EXPECT_EQ(canonical_result(run_job(plugin_job(2, R"({"period_s":0.5})"))), canonical_result(run_job([] {
              JobSpec none;
              none.encounter_index = 2;
              return none;
            }())));
}

// ... and the host flies the plug-in's command, not the nominal: a plug-in
// commanding 2 m/s more climb than the nominal from its first update on takes
// the host's altitude away from the unequipped run's at 2 m/s once the
// autopilot has followed (the pass-through test above would pass if the
// adapter ignored the command).
TEST(PluginLogic, TheHostFliesThePluginsCommand) {
  for (std::uint64_t e : {0u, 3u}) {
    JobTrace trace;
    const JobResult r = run_job(plugin_job(e, R"({"climb_mps":2})"), &trace);
    EXPECT_TRUE(r.alert) << "encounter " << e;
    EXPECT_EQ(r.first_alert_s, trace.equipped.front().time_s) << "encounter " << e;
    ASSERT_EQ(trace.equipped.size(), trace.unequipped.size());
    const auto above = [&](std::size_t k) {  // how far the equipped host is above the unequipped one [m]
      return trace.unequipped[k].host.position_m.z() - trace.equipped[k].host.position_m.z();
    };
    // Between 20 s and the end of the run, the gap grows at the commanded 2 m/s.
    std::size_t k20 = 0;
    while (trace.equipped[k20].time_s < 20.0) ++k20;
    const std::size_t last = trace.equipped.size() - 1;
    const double rate = (above(last) - above(k20)) / (trace.equipped[last].time_s - trace.equipped[k20].time_s);
    EXPECT_NEAR(rate, 2.0, 0.02) << "encounter " << e;
    EXPECT_GT(above(k20), 0.0) << "encounter " << e;
  }
}

TEST(PluginLogic, RefusesAnotherAbiVersionAMissingEntryAndACreateError) {
  const std::string abi = error_of([] { check_plugin(kPluginDir + "/libcafarm_test_plugin_abi99.so", "{}"); });
  EXPECT_NE(abi.find("built against plug-in ABI version 99, this cafarm speaks version 1"), std::string::npos) << abi;
  const std::string size = error_of([] { check_plugin(kPluginDir + "/libcafarm_test_plugin_size40.so", "{}"); });
  EXPECT_NE(size.find("its function table has 40 bytes, ABI version 1 has " + std::to_string(sizeof(cafarm_logic_plugin))),
            std::string::npos)
      << size;
  const std::string entry = error_of([] { check_plugin(kPluginDir + "/libcafarm_test_plugin_no_entry.so", "{}"); });
  EXPECT_NE(entry.find("missing symbol cafarm_logic_plugin_entry"), std::string::npos) << entry;
  const std::string create = error_of([] { check_plugin(kPlugin, R"({"refuse":true})"); });
  EXPECT_NE(create.find("create() refused the parameters {\"refuse\":true}: parameter 'refuse' is true"),
            std::string::npos)
      << create;
  const std::string missing = error_of([] { check_plugin("/nonexistent/plugin.so", "{}"); });
  EXPECT_NE(missing.find("plug-in /nonexistent/plugin.so: cannot read the file"), std::string::npos) << missing;
  EXPECT_EQ(check_plugin(kPlugin, "{}"), file_sha256(kPlugin));
}

TEST(PluginLogic, AFileOfAnotherHashIsRefusedNamingBoth) {
  const std::string expected(64, '0');
  const std::string e = error_of([&] { make_plugin_logic(kPlugin, "{}", expected); });
  EXPECT_NE(e.find("SHA-256 mismatch: the campaign expects " + expected + ", this host's file has " + file_sha256(kPlugin)),
            std::string::npos)
      << e;
  JobSpec spec = plugin_job(0);
  spec.plugin->sha256 = expected;
  EXPECT_NE(error_of([&] { run_job(spec); }).find("SHA-256 mismatch"), std::string::npos);
}

TEST(PluginLogic, OutputsOutOfRangeFailTheJobWithTheReason) {
  const std::string e = error_of([] { run_job(plugin_job(0, R"({"bad_mode":true})")); });
  EXPECT_NE(e.find("returned mode = 7: allowed 0..3"), std::string::npos) << e;
}

// Issue 27 item 9: a command the host flies (any mode but conflict detection)
// outside its envelope fails the job naming the field, instead of being
// clamped into it and flown (a zeroed command flew north at the lowest speed).
TEST(PluginLogic, AFlownCommandOutsideTheEnvelopeFailsTheJobNamingTheField) {
  const std::string e = error_of([] { run_job(plugin_job(0, R"({"zero_command_s":10})")); });
  EXPECT_NE(e.find("update() at t = 10.0"), std::string::npos) << e;
  EXPECT_NE(e.find("returned command.ground_speed_mps = 0 in a mode other than conflict detection"), std::string::npos)
      << e;
  EXPECT_NE(e.find("outside the host's envelope, allowed >= 0 with an airspeed"), std::string::npos) << e;
  // The same command while only detecting is not flown, so not refused.
  EXPECT_NO_THROW(run_job(plugin_job(0, "{}")));
}

// cafarm/logic_plugin_parameters.h: the flat reader C plug-ins get instead of a JSON parser.
TEST(PluginParameters, ReadsNumbersAndBooleansRefusesOtherTypesUnknownKeysAndMalformedText) {
  const char* json = R"({"gain":2.5,"on":true,"off":false,"name":"x","nested":{"gain":9,"s":"}"},"list":[1,{"a":2}],)"
                     R"("neg":-1e-3, "esc\"aped":1})";
  double v = 7.0;
  EXPECT_EQ(cafarm_parameter_number(json, "gain", &v), CAFARM_PARAMETER_OK);
  EXPECT_EQ(v, 2.5);
  EXPECT_EQ(cafarm_parameter_number(json, "on", &v), CAFARM_PARAMETER_OK);
  EXPECT_EQ(v, 1.0);
  EXPECT_EQ(cafarm_parameter_number(json, "off", &v), CAFARM_PARAMETER_OK);
  EXPECT_EQ(v, 0.0);
  EXPECT_EQ(cafarm_parameter_number(json, "neg", &v), CAFARM_PARAMETER_OK);
  EXPECT_EQ(v, -1e-3);
  v = 7.0;
  EXPECT_EQ(cafarm_parameter_number(json, "missing", &v), CAFARM_PARAMETER_ABSENT);
  EXPECT_EQ(v, 7.0);
  EXPECT_EQ(cafarm_parameter_number(json, "s", &v), CAFARM_PARAMETER_ABSENT);  // nested keys are not top-level
  for (const char* other : {"name", "nested", "list"})
    EXPECT_EQ(cafarm_parameter_number(json, other, &v), CAFARM_PARAMETER_NOT_A_NUMBER) << other;
  EXPECT_EQ(cafarm_parameter_number("{}", "gain", &v), CAFARM_PARAMETER_ABSENT);
  EXPECT_EQ(cafarm_parameter_number(" { \"gain\" : 3 } ", "gain", &v), CAFARM_PARAMETER_OK);
  EXPECT_EQ(v, 3.0);
  for (const char* bad : {"", "[]", "{", "{\"gain\":}", "{\"gain\" 1}", "{\"gain\":1,}", "{\"gain\":1} x", "{\"a\":\"open}"})
    EXPECT_EQ(cafarm_parameter_number(bad, "gain", &v), CAFARM_PARAMETER_MALFORMED) << bad;
  const char* allowed[] = {"gain", "on"};
  char unknown[8];
  EXPECT_EQ(cafarm_parameters_unknown_key(R"({"gain":1,"on":true})", allowed, 2, unknown, sizeof unknown),
            CAFARM_PARAMETER_OK);
  EXPECT_EQ(cafarm_parameters_unknown_key(R"({"gain":1,"gian":2})", allowed, 2, unknown, sizeof unknown),
            CAFARM_PARAMETER_UNKNOWN_KEY);
  EXPECT_STREQ(unknown, "gian");
  EXPECT_EQ(cafarm_parameters_unknown_key(R"({"a_very_long_key":1})", allowed, 2, unknown, sizeof unknown),
            CAFARM_PARAMETER_UNKNOWN_KEY);
  EXPECT_STREQ(unknown, "a_very_");  // truncated to the buffer
  EXPECT_EQ(cafarm_parameters_unknown_key("{", allowed, 2, unknown, sizeof unknown), CAFARM_PARAMETER_MALFORMED);
}

// A file replaced under a running process (renamed over, as install(1) does)
// is noticed: its new hash is compared, and the new build is what loads.
TEST(PluginLogic, AReplacedFileIsHashedAndLoadedAgain) {
  const auto path = scratch("replaced.so");
  const auto temp = scratch("replaced.so.new");
  std::filesystem::copy_file(kPlugin, path, std::filesystem::copy_options::overwrite_existing);
  const std::string first = file_sha256(path.string());
  EXPECT_EQ(check_plugin(path.string(), "{}"), first);
  std::filesystem::copy_file(kPluginDir + "/libcafarm_test_plugin_abi99.so", temp,
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::rename(temp, path);
  const std::string old_hash = error_of([&] { make_plugin_logic(path.string(), "{}", first); });
  EXPECT_NE(old_hash.find("SHA-256 mismatch: the campaign expects " + first), std::string::npos) << old_hash;
  const std::string reloaded = error_of([&] { check_plugin(path.string(), "{}"); });
  EXPECT_NE(reloaded.find("ABI version 99"), std::string::npos) << reloaded;

  // While an instance of the old build lives, the new file cannot be loaded under the same name.
  std::filesystem::copy_file(kPlugin, temp, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::rename(temp, path);
  auto alive = make_plugin_logic(path.string(), "{}", first);
  std::filesystem::copy_file(kPlugin, temp, std::filesystem::copy_options::overwrite_existing);
  { std::ofstream(temp, std::ios::app) << "x"; }  // another file: another hash
  std::filesystem::rename(temp, path);
  const std::string stale = error_of([&] { check_plugin(path.string(), "{}"); });
  EXPECT_NE(stale.find("the old build is still loaded: restart this process"), std::string::npos) << stale;
  alive.reset();
}

// Issue 26, item 3: once restricted (a worker's --plugin-dir), a plug-in
// loads only from a file inside those directories, its path resolved first:
// a file elsewhere, ".." out of the directory and a symbolic link pointing
// out are refused naming the rule; inside, the same file loads. (In a child
// process: the restriction is for the rest of the process.)
TEST(PluginLogic, OnlyFilesInsideThePluginDirectoriesLoadOnceRestricted) {
  const auto allowed = scratch("allowed"), elsewhere = scratch("elsewhere");
  std::filesystem::create_directories(allowed);
  std::filesystem::create_directories(elsewhere);
  std::filesystem::copy_file(kPlugin, allowed / "p.so", std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(kPlugin, elsewhere / "p.so", std::filesystem::copy_options::overwrite_existing);
  std::filesystem::remove(allowed / "link.so");
  std::filesystem::create_symlink(elsewhere / "p.so", allowed / "link.so");
  std::filesystem::create_directories(scratch("allowed-not"));
  std::filesystem::copy_file(kPlugin, scratch("allowed-not") / "p.so", std::filesystem::copy_options::overwrite_existing);
  const std::string sha = file_sha256(kPlugin);
  EXPECT_EXIT(
      {
        int failures = 0;
        auto expect_refused = [&](const std::string& path) {
          const std::string e = error_of([&] { make_plugin_logic(path, "{}", sha); });
          if (e.find("is not in a plug-in directory of this worker (this worker loads plug-ins only from the "
                     "directories it was started with, --plugin-dir: " +
                     std::filesystem::canonical(allowed).string() + "; docs/plugins.md)") == std::string::npos) {
            std::fprintf(stderr, "not refused as expected: %s: %s\n", path.c_str(), e.c_str());
            ++failures;
          }
        };
        restrict_plugin_directories({allowed.string()});
        expect_refused((elsewhere / "p.so").string());
        expect_refused((allowed / ".." / "elsewhere" / "p.so").string());
        expect_refused((allowed / "link.so").string());
        expect_refused((scratch("allowed-not") / "p.so").string());  // a name that only starts like the directory
        if (const std::string e = error_of([&] { make_plugin_logic((allowed / "p.so").string(), "{}", sha); });
            !e.empty()) {
          std::fprintf(stderr, "refused inside the directory: %s\n", e.c_str());
          ++failures;
        }
        restrict_plugin_directories({});  // none given: no plug-in at all
        const std::string none = error_of([&] { make_plugin_logic((allowed / "p.so").string(), "{}", sha); });
        if (none.find("--plugin-dir: none given") == std::string::npos) {
          std::fprintf(stderr, "loaded with no directory: %s\n", none.c_str());
          ++failures;
        }
        std::exit(failures == 0 ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
  EXPECT_NE(error_of([] { restrict_plugin_directories({"/nonexistent/plugins"}); }).find(
                "--plugin-dir /nonexistent/plugins: not a directory"),
            std::string::npos);
}

// Issue 26, item 8: a file rewritten in place (truncated, then other bytes:
// `cp` onto it) under a process that loaded it changes nothing that is
// loaded: the process runs its own copy of the bytes it hashed. (Mapped from
// the file itself, the next call into it was a SIGBUS.)
TEST(PluginLogic, AFileRewrittenInPlaceAfterLoadingLeavesTheLoadedCodeAlone) {
  const auto path = scratch("in-place.so");
  std::filesystem::copy_file(kPlugin, path, std::filesystem::copy_options::overwrite_existing);
  const std::string sha = file_sha256(path.string());
  EXPECT_EXIT(
      {
        JobSpec spec = plugin_job(3);
        spec.plugin->path = path.string();
        spec.plugin->sha256 = sha;
        const JobResult before = run_job(spec);
        auto alive = make_plugin_logic(path.string(), "{}", sha);
        { std::ofstream(path, std::ios::binary | std::ios::trunc) << "not a plug-in any more"; }
        alive.reset();  // the plug-in's destroy(): code of the loaded file
        // A job of the pinned build now fails (the file is another), loudly.
        const std::string e = error_of([&] { run_job(spec); });
        std::exit(e.find("SHA-256 mismatch") != std::string::npos && before.outcome == run_job(plugin_job(3)).outcome
                      ? 0
                      : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST(PluginSpec, JobSpecJsonCarriesThePluginOnlyWhenThereIsOne) {
  JobSpec builtin;
  builtin.logic = "CAS-30-500";
  EXPECT_EQ(nlohmann::json(builtin).dump().find("plugin"), std::string::npos);
  const JobSpec spec = plugin_job(4, R"({"a":[1,2.5],"b":{"c":true}})");
  const std::string text = nlohmann::json(spec).dump();
  EXPECT_NE(text.find(R"("plugin":{"parameters":{"a":[1,2.5],"b":{"c":true}},"path":")"), std::string::npos) << text;
  EXPECT_EQ(nlohmann::json::parse(text).get<JobSpec>(), spec);
  JobSpec bad = spec;
  bad.plugin->sha256 = "xyz";
  bad.plugin->path = "relative.so";
  const std::string e = error_of([&] { validate(bad); });
  EXPECT_NE(e.find("plugin.path \"relative.so\": allowed an absolute path"), std::string::npos) << e;
  EXPECT_NE(e.find("plugin.sha256 \"xyz\": allowed 64 lowercase hex digits"), std::string::npos) << e;
  bad = spec;
  bad.logic = "none";
  EXPECT_NE(error_of([&] { validate(bad); }).find("must not be empty nor \"none\""), std::string::npos);
}

std::string plugin_sweep(const std::string& logic_table) {
  return "name = \"p\"\n[encounters]\ncount = 3\nseed = 1\n[[conditions]]\nname = \"cooperative-0\"\n" + logic_table;
}

TEST(PluginSweep, AKindPluginTableBecomesTheJobsPlugin) {
  const Sweep s = parse_sweep(plugin_sweep("[[logics]]\nname = \"mine\"\nkind = \"plugin\"\npath = \"lib/x.so\"\n"
                                           "[logics.parameters]\nclimb_mps = 5\nname = \"v\"\n[logics.parameters.gains]\nk = 0.5\n"),
                              "p.toml");
  ASSERT_EQ(s.logic_names(), std::vector<std::string>{"mine"});
  ASSERT_EQ(s.plugins.count("mine"), 1u);
  EXPECT_EQ(s.plugins.at("mine").path, "lib/x.so");
  EXPECT_EQ(s.plugins.at("mine").parameters_json, R"({"climb_mps":5,"gains":{"k":0.5},"name":"v"})");
  ASSERT_TRUE(s.job(2).plugin.has_value());
  EXPECT_EQ(s.job(2).logic, "mine");
  EXPECT_EQ(sweep_from_json(sweep_to_json(s)).plugins, s.plugins);
}

TEST(PluginSweep, RefusesOtherKindsBuiltinNamesUnknownKeysAndNoPath) {
  auto error = [](const std::string& table) {
    return error_of([&] { parse_sweep(plugin_sweep(table), "p.toml"); });
  };
  EXPECT_NE(error("[[logics]]\nname = \"b\"\nkind = \"plug-in\"\n").find("'logics[0].kind' = \"plug-in\""), std::string::npos);
  EXPECT_NE(error("[[logics]]\nname = \"CAS-30-500\"\nkind = \"plugin\"\npath = \"x.so\"\n").find("is a built-in logic's name"),
            std::string::npos);
  EXPECT_NE(error("[[logics]]\nname = \"none\"\nkind = \"plugin\"\npath = \"x.so\"\n").find("is a built-in logic's name"),
            std::string::npos);
  EXPECT_NE(error("[[logics]]\nname = \"m\"\nkind = \"plugin\"\npath = \"x.so\"\npaht = 1\n").find("unknown key 'logics[0].paht'"),
            std::string::npos);
  EXPECT_NE(error("[[logics]]\nname = \"m\"\nkind = \"plugin\"\n").find("'logics[0].path' must be the plug-in's file"),
            std::string::npos);
  EXPECT_NE(error("[[logics]]\nname = \"m\"\nkind = \"plugin\"\npath = \"x.so\"\n[[logics]]\nname = \"m\"\nkind = \"plugin\"\npath = \"y.so\"\n")
                .find("is listed twice"),
            std::string::npos);
}

// load_sweep: a relative path is the sweep file's folder's, the hash is recorded, a broken plug-in refused.
TEST(PluginSweep, LoadSweepResolvesThePathAndPinsTheHash) {
  const auto dir = scratch("sweepdir");
  std::filesystem::create_directories(dir / "lib");
  std::filesystem::copy_file(kPlugin, dir / "lib" / "p.so", std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir / "s.toml") << plugin_sweep("[[logics]]\nname = \"mine\"\nkind = \"plugin\"\npath = \"lib/p.so\"\n");
  const Sweep s = load_sweep((dir / "s.toml").string());
  EXPECT_EQ(s.plugins.at("mine").path, (dir / "lib" / "p.so").string());
  EXPECT_EQ(s.plugins.at("mine").sha256, file_sha256(kPlugin));
  validate(s.job(0));
  std::ofstream(dir / "bad.toml") << plugin_sweep("[[logics]]\nname = \"mine\"\nkind = \"plugin\"\npath = \"lib/p.so\"\n"
                                                  "[logics.parameters]\nrefuse = true\n");
  const std::string e = error_of([&] { load_sweep((dir / "bad.toml").string()); });
  EXPECT_NE(e.find("logic 'mine': plug-in " + (dir / "lib" / "p.so").string() + ": create() refused"), std::string::npos) << e;
}

// A plug-in job whose spec would not fit the worker's spec text is refused when the sweep loads.
// A sweep file's lines are at most 4096 characters, so a parsed sweep's
// specs fit the 65536 a worker reads (a resolved deliberative table is about
// 10 kB); a sweep made in code is checked all the same, whatever its logic.
TEST(PluginSweep, AJobSpecLongerThanAWorkerReadsIsRefused) {
  Sweep sweep = parse_sweep(plugin_sweep("[[logics]]\nname = \"mine\"\nkind = \"plugin\"\npath = \"/x/p.so\"\n"
                                         "[[logics]]\nname = \"CAS-30-500-TPX\"\n"),
                            "p.toml");
  EXPECT_NO_THROW(check_job_spec_sizes(sweep, "p.toml"));
  sweep.conditions[0].name = std::string(66000, 'c');
  const std::string e = error_of([&] { check_job_spec_sizes(sweep, "p.toml"); });
  EXPECT_NE(e.find("logic 'mine' under condition 'cccc"), std::string::npos) << e;
  EXPECT_NE(e.find("a worker reads at most 65536 (shorten the condition's name, or the plug-in's path or parameters)"),
            std::string::npos)
      << e;
}

}  // namespace
}  // namespace cafarm
