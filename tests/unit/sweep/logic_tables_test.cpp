// Unit tests of [[logics]] tables and condition model parameters (issue 11):
// the registry parses them with units at the edge, refuses bad keys, units
// and values naming key, value and range, and a table equal to a shorthand
// gives the shorthand's job specs and results.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>

#include "evaluation/digest.hpp"
#include "logic/logic_factory.hpp"
#include "sim/in_process.hpp"
#include "sweep/parameters_doc.hpp"
#include "sweep/sweep.hpp"
#include "unit/sweep/sweep_error.hpp"

namespace cafarm {
namespace {

// A sweep of `count` encounters, one ideal condition (or `condition_extra`
// lines in it) and the logic text given (an array or [[logics]] tables).
// An inline `logics = [...]` goes before the tables (TOML would put it in the last one).
std::string sweep_text(const std::string& logics, int count = 4, const std::string& condition_extra = "") {
  const bool inline_array = logics.rfind("logics =", 0) == 0;
  return "name = \"t\"\n" + (inline_array ? logics + "\n" : "") + "[encounters]\ncount = " + std::to_string(count) +
         "\nseed = 1\n[[conditions]]\nname = \"cooperative-0\"\n" + condition_extra + "\n" +
         (inline_array ? "" : logics + "\n");
}

std::string job_json(const Sweep& s, std::uint64_t job) { return nlohmann::json(s.job(job)).dump(); }

// How many jobs of two runs of equally many jobs have different results (errors fail the test).
std::size_t changed_results(const std::vector<JobOutcome>& a, const std::vector<JobOutcome>& b) {
  EXPECT_EQ(a.size(), b.size());
  std::size_t changed = 0;
  for (std::size_t job = 0; job < std::min(a.size(), b.size()); ++job) {
    EXPECT_EQ(a[job].error, "") << "job " << job;
    EXPECT_EQ(b[job].error, "") << "job " << job;
    changed += canonical_result(a[job].result) != canonical_result(b[job].result);
  }
  return changed;
}

TEST(LogicTables, TableOfAShorthandGivesTheShorthandsJobSpecs) {
  struct Case {
    const char* shorthand;
    const char* table;
  };
  const Case cases[] = {
      {"CAS-30-500", "kind = \"baseline\""},
      {"CAS-15-820", "kind = \"baseline\"\ntime_threshold_s = 15\ndistance_threshold_ft = 820"},
      {"CAS-30-500@2Hz", "kind = \"baseline\"\nupdate_rate_hz = 2"},
      {"CAS-30-500-TP", "kind = \"deliberative\""},
      {"CAS-30-500-TP@2Hz", "kind = \"deliberative\"\nupdate_rate_hz = 2"},
      {"CAS-30-500-TP+volume", "kind = \"deliberative\"\nimprovements.volume = true"},
      {"CAS-30-500-TPX+detect10",
       "kind = \"deliberative\"\n[logics.improvements]\nvolume = true\nreactive = true\nhysteresis = true\n"
       "dense = true\nenvelope = true\nfallback = true\naccel = true\ndetect10 = true"},
      {"none", "kind = \"none\""},
  };
  for (const Case& c : cases) {
    const Sweep by_name = parse_sweep(sweep_text(std::string("logics = [\"") + c.shorthand + "\"]"), "a.toml");
    const Sweep by_table =
        parse_sweep(sweep_text(std::string("[[logics]]\nname = \"") + c.shorthand + "\"\n" + c.table), "b.toml");
    ASSERT_EQ(by_table.logics.size(), 1u);
    EXPECT_EQ(by_table.logics[0].kind, "") << c.shorthand << ": stored as the shorthand";
    EXPECT_EQ(job_json(by_name, 3), job_json(by_table, 3)) << c.shorthand;
    EXPECT_EQ(sweep_to_json(by_name), sweep_to_json(by_table)) << c.shorthand;
    EXPECT_EQ(ResultsDigest(by_table.digest_labels()).hex(), ResultsDigest(by_name.digest_labels()).hex()) << c.shorthand;
  }
}

TEST(LogicTables, ALabelledTableGivesTheShorthandsResults) {
  const Sweep s = parse_sweep(sweep_text("logics = [\"CAS-30-500\", {name = \"reactive\", kind = \"baseline\"}]", 12),
                              "t.toml");
  ASSERT_EQ(s.logics.size(), 2u);
  EXPECT_EQ(s.logics[1].kind, "baseline");
  EXPECT_EQ(s.logics[1].parameters, resolve_logic_name("CAS-30-500").at("parameters"));
  const JobSpec table_job = s.job(12 + 5);
  EXPECT_EQ(table_job.logic, "reactive");
  EXPECT_EQ(table_job.logic_kind, "baseline");
  // The spec carries everything: it round-trips through JSON unchanged.
  const std::string text = nlohmann::json(table_job).dump();
  EXPECT_EQ(nlohmann::json::parse(text).get<JobSpec>(), table_job);
  EXPECT_EQ(nlohmann::json(nlohmann::json::parse(text).get<JobSpec>()).dump(), text);
  const auto outcomes = run_sweep_in_process(s, {});
  int alerts = 0;
  for (std::uint64_t i = 0; i < 12; ++i) {
    ASSERT_EQ(outcomes[i].error, "");
    EXPECT_EQ(canonical_result(outcomes[i].result), canonical_result(outcomes[12 + i].result)) << "encounter " << i;
    alerts += outcomes[i].result.alert;
  }
  EXPECT_GT(alerts, 0);  // the comparison covers the logic's resolutions, not only silence
  // The digest covers every logic's name and resolved parameters.
  const DigestLabels labels = s.digest_labels();
  ASSERT_EQ(labels.logics.size(), 2u);
  EXPECT_EQ(labels.logics[1].name, "reactive");
  EXPECT_EQ(labels.logics[1].kind, "baseline");
  EXPECT_NE(labels.logics[1].parameters.dump().find("\"detection.distance_threshold_m\":152.4"), std::string::npos);
  EXPECT_EQ(labels.logics[0].parameters, labels.logics[1].parameters);
}

TEST(LogicTables, KeysAreGivenInTheirUnitsAndStoredInSi) {
  const Sweep s = parse_sweep(sweep_text("[[logics]]\nname = \"TP-H300\"\nkind = \"deliberative\"\n"
                                         "time_threshold_s = 30\ndistance_threshold_ft = 500\n"
                                         "planner.separation_vertical_ft = 300\ninitial_plan = \"baseline_resolution\"\n"
                                         "planner.volume_scale = 1.5"),
                              "t.toml");
  const nlohmann::json& p = s.logics.at(0).parameters;
  EXPECT_EQ(s.logics[0].kind, "deliberative");
  EXPECT_DOUBLE_EQ(p.at("planner.separation_vertical_m").get<double>(), 300 * 0.3048);
  EXPECT_EQ(p.at("planner.volume_scale").get<double>(), 1.5);
  EXPECT_EQ(p.at("initial_plan"), "baseline_resolution");
  EXPECT_EQ(p.at("baseline.update_rate_hz").get<double>(), 2.0);  // the deliberative default planning rate
  // What the worker builds from the spec is these parameters.
  EXPECT_NO_THROW(validate_logic("deliberative", p));
  EXPECT_NE(make_logic("deliberative", p), nullptr);
  const std::string spec = nlohmann::json(s.job(0)).dump();
  EXPECT_LT(spec.size(), 65536u);  // within what a worker parses (idl/bus.hpp kMaxSpecText)
  // The 300 ft reaches the planner: the same table with the default 100 ft plans, and so flies,
  // otherwise in some of 8 encounters (everything else equal).
  const std::string table = "[[logics]]\nname = \"TP-H\"\nkind = \"deliberative\"\n";
  const Sweep h300 = parse_sweep(sweep_text(table + "planner.separation_vertical_ft = 300", 8), "t.toml");
  const Sweep h100 = parse_sweep(sweep_text(table + "planner.separation_vertical_ft = 100", 8), "t.toml");
  EXPECT_DOUBLE_EQ(h100.logics.at(0).parameters.at("planner.separation_vertical_m").get<double>(), 100 * 0.3048);
  EXPECT_GT(changed_results(run_sweep_in_process(h300, {}), run_sweep_in_process(h100, {})), 0u);
}

TEST(LogicTables, BadInputIsRefusedNamingKeyValueAndRange) {
  auto table = [](const std::string& body) {
    return error_of(sweep_text("[[logics]]\nname = \"x\"\nkind = \"deliberative\"\n" + body));
  };
  EXPECT_NE(table("planner.separation_vertical_ft = -3")
                .find("logics[0].planner.separation_vertical_ft = -3: allowed [1, 300000] ft"),
            std::string::npos)
      << table("planner.separation_vertical_ft = -3");
  // A unit typo names the key in the right unit.
  const std::string unit = table("planner.separation_vertical_m = 90");
  EXPECT_NE(unit.find("'logics[0].planner.separation_vertical_m': this parameter is given in ft, as "
                      "'logics[0].planner.separation_vertical_ft'"),
            std::string::npos)
      << unit;
  EXPECT_NE(table("planner.nonsense = 1").find("unknown key 'logics[0].planner.nonsense'"), std::string::npos);
  EXPECT_NE(table("initial_plan = \"zigzag\"").find("\"straight_line\" or \"baseline_resolution\""), std::string::npos);
  EXPECT_NE(table("improvements.volume = 1").find("must be true or false"), std::string::npos);
  EXPECT_NE(table("planner.collocation_points = 30.5").find("must be an integer"), std::string::npos);
  EXPECT_NE(table("update_rate_hz = 3").find("whole multiple"), std::string::npos);
  EXPECT_NE(table("planner.speed_min_mps = 200").find("planner.speed_min_mps: allowed < speed_max_mps"),
            std::string::npos);
  EXPECT_NE(error_of(sweep_text("[[logics]]\nname = \"x\"\nkind = \"magic\"")).find("allowed none, baseline"),
            std::string::npos);
  EXPECT_NE(error_of(sweep_text("[[logics]]\nname = \"x\"\ntime_threshold_s = 3")).find("missing key 'logics[0].kind'"),
            std::string::npos);
  EXPECT_NE(error_of(sweep_text("[[logics]]\nname = \"x\"\nkind = \"none\"\nupdate_rate_hz = 3"))
                .find("unknown key 'logics[0].update_rate_hz'"),
            std::string::npos);
  // A shorthand's name on other parameters would mislabel every result.
  EXPECT_NE(error_of(sweep_text("[[logics]]\nname = \"CAS-30-500\"\nkind = \"baseline\"\nbubble_radius_ft = 3000"))
                .find("is the shorthand of other parameters"),
            std::string::npos);
  EXPECT_NE(error_of(sweep_text("logics = [\"CAS-30-500\", {name = \"CAS-30-500\"}]")).find("listed twice"),
            std::string::npos);
}

// A plug-in table beside shorthands and other tables: parsed as written (load_sweep loads it).
TEST(LogicTables, PluginTableMixesWithShorthandsAndTables) {
  const std::string text = sweep_text(
      "logics = [\"CAS-30-500\", {name = \"TP-H300\", kind = \"deliberative\", planner.separation_vertical_ft = 300}, "
      "{name = \"mine\", kind = \"plugin\", path = \"/opt/mine.so\", parameters = {gain = 2.5, mode = \"vertical\"}}]");
  const Sweep s = parse_sweep(text, "t.toml");
  ASSERT_EQ(s.logic_names(), (std::vector<std::string>{"CAS-30-500", "TP-H300", "mine"}));
  EXPECT_EQ(s.logics.at(2).kind, "plugin");
  EXPECT_EQ(s.plugins.at("mine").path, "/opt/mine.so");
  EXPECT_EQ(nlohmann::json::parse(s.plugins.at("mine").parameters_json),
            (nlohmann::json{{"gain", 2.5}, {"mode", "vertical"}}));
  const JobSpec plugin_job = s.job(2 * s.encounter_count);
  ASSERT_TRUE(plugin_job.plugin.has_value());
  EXPECT_TRUE(plugin_job.logic_kind.empty());
  EXPECT_EQ(s.job(s.encounter_count).logic_kind, "deliberative");
  EXPECT_FALSE(s.job(s.encounter_count).plugin.has_value());
  const Sweep back = sweep_from_json(sweep_to_json(s));
  EXPECT_EQ(back.logics, s.logics);
  EXPECT_EQ(back.plugins, s.plugins);
  EXPECT_NE(error_of(sweep_text("[[logics]]\nname = \"m\"\nkind = \"plugin\"")).find("'logics[0].path' must be the plug-in's file"),
            std::string::npos);
}

TEST(LogicTables, ConditionsTakeSurveillanceAndIntruderParameters) {
  const Sweep plain = parse_sweep(sweep_text("logics = [\"CAS-30-500\"]"), "t.toml");
  const Sweep s = parse_sweep(sweep_text("logics = [\"CAS-30-500\"]", 4,
                                         "noise_level = 1\nsurveillance.sigma_north_ft = 100\n"
                                         "surveillance.for_azimuth_deg = 90\nintruder.sigma_track_deg = 2"),
                              "t.toml");
  const ConditionSpec& c = s.conditions.at(0);
  EXPECT_DOUBLE_EQ(c.surveillance.sigma_north_m, 100 * 0.3048);
  EXPECT_DOUBLE_EQ(c.surveillance_params().for_azimuth_rad, 90 * units::deg);
  EXPECT_TRUE(c.surveillance_params().noise_enabled);
  EXPECT_DOUBLE_EQ(c.intruder_params().sigma_track_rad, 2 * units::deg);
  // Plain conditions keep the JSON they always had; the others carry their models'.
  const nlohmann::json plain_json = plain.conditions.at(0);
  EXPECT_FALSE(plain_json.contains("surveillance"));
  const nlohmann::json j = c;
  EXPECT_TRUE(j.contains("surveillance") && j.contains("intruder"));
  EXPECT_EQ(j.get<ConditionSpec>(), c);
  EXPECT_EQ(sweep_from_json(sweep_to_json(s)).conditions, s.conditions);
  EXPECT_EQ(s.digest_labels().conditions.at(0).parameters, c.resolved_parameters());
  EXPECT_NE(s.digest_labels().conditions.at(0).parameters, plain.digest_labels().conditions.at(0).parameters);
  // Noisier measurements change what the logic sees, and so some result of 20 encounters: the
  // results compared, not the digests (those differ by the noisy condition's labels alone).
  const Sweep noisy = parse_sweep(sweep_text("logics = [\"CAS-30-500\"]", 20, "noise_level = 1\nsurveillance.sigma_north_ft = 400"),
                                  "t.toml");
  const Sweep nominal = parse_sweep(sweep_text("logics = [\"CAS-30-500\"]", 20, "noise_level = 1"), "t.toml");
  EXPECT_GT(changed_results(run_sweep_in_process(noisy, {}), run_sweep_in_process(nominal, {})), 0u);

  auto condition_error = [](const std::string& lines) {
    return error_of(sweep_text("logics = [\"none\"]", 4, lines));
  };
  EXPECT_NE(condition_error("surveillance.for_azimuth_deg = 200")
                .find("conditions[0].surveillance.for_azimuth_deg = 200: allowed (0, 180] deg"),
            std::string::npos)
      << condition_error("surveillance.for_azimuth_deg = 200");
  EXPECT_NE(condition_error("surveillance.for_azimuth_rad = 1").find("given in deg"), std::string::npos);
  EXPECT_NE(condition_error("intruder.ground_speed_min_kt = 500").find("allowed < ground_speed_max_kt"),
            std::string::npos);
  EXPECT_NE(condition_error("noise_level = 101").find("conditions[0].noise_level = 101: allowed [0, 100]"),
            std::string::npos);
  EXPECT_NE(condition_error("surveillance.noise_level = 1").find("unknown key 'conditions[0].surveillance.noise_level'"),
            std::string::npos);
}

// Issue 27 item 3: a typo is answered with the key it is a slip of, a key
// without its unit suffix with the suffix, never with a key of another name.
TEST(LogicTables, TyposAreAnsweredWithTheNearestKeyAndMissingUnitsWithTheSuffix) {
  auto condition_error = [](const std::string& lines) { return error_of(sweep_text("logics = [\"none\"]", 4, lines)); };
  const std::string level = condition_error("noise_levle = 2.0");
  EXPECT_NE(level.find("unknown key 'conditions[0].noise_levle': did you mean 'conditions[0].noise_level'?"),
            std::string::npos)
      << level;
  EXPECT_EQ(level.find("given in"), std::string::npos) << level;
  const std::string regard = condition_error("field_of_regrad = true");
  EXPECT_NE(regard.find("did you mean 'conditions[0].field_of_regard'?"), std::string::npos) << regard;
  EXPECT_NE(condition_error("nmae = \"x\"").find("did you mean 'conditions[0].name'?"), std::string::npos);
  EXPECT_NE(condition_error("surveillance.alhpa = 0.5").find("did you mean 'conditions[0].surveillance.alpha'?"),
            std::string::npos);
  // Only the suffix missing; another unit's suffix; both parameters of one name.
  const std::string range = condition_error("surveillance.for_range = 3");
  EXPECT_NE(range.find("the key ends with its unit: this parameter is given in NM, as "
                       "'conditions[0].surveillance.for_range_nm'"),
            std::string::npos)
      << range;
  const std::string sigma = condition_error("surveillance.sigma_north_m = 3");
  EXPECT_NE(sigma.find("given in ft, as 'conditions[0].surveillance.sigma_north_ft' or in ft/s, as "
                       "'conditions[0].surveillance.sigma_north_ft_s'"),
            std::string::npos)
      << sigma;
  auto table = [](const std::string& body) {
    return error_of(sweep_text("[[logics]]\nname = \"x\"\nkind = \"deliberative\"\n" + body));
  };
  const std::string vertical = table("planner.separation_vertical = 300");
  EXPECT_NE(vertical.find("unknown key 'logics[0].planner.separation_vertical': the key ends with its unit: this "
                          "parameter is given in ft, as 'logics[0].planner.separation_vertical_ft'"),
            std::string::npos)
      << vertical;
  // Nothing close: no suggestion, the list of where the keys are.
  const std::string far = table("planner.nonsense = 1");
  EXPECT_EQ(far.find("did you mean"), std::string::npos) << far;
  EXPECT_NE(far.find("the keys allowed here"), std::string::npos) << far;
}

// Issue 27 item 3: `cafarm logics --name N` prints a table that, pasted into a
// sweep, is the shorthand (its job specs byte for byte), and one value changed
// under another name changes only that value.
TEST(LogicTables, PrintedTableOfAShorthandIsTheShorthand) {
  for (const char* name : {"CAS-30-500", "CAS-15-6560@2Hz", "CAS-30-500-TP", "CAS-30-500-TPX",
                           "CAS-15-820-TPX~reactive+blind@1Hz"}) {
    const std::string table = logic_table_toml(name);
    const Sweep pasted = parse_sweep(sweep_text(table), "t.toml");
    const Sweep shorthand = parse_sweep(sweep_text(std::string("logics = [\"") + name + "\"]"), "t.toml");
    EXPECT_EQ(job_json(pasted, 1), job_json(shorthand, 1)) << table;
  }
  std::string table = logic_table_toml("CAS-30-500-TPX");
  const std::string line = "planner.separation_vertical_ft = 100  # ft\n";
  ASSERT_NE(table.find(line), std::string::npos) << table;
  table.replace(table.find(line), line.size(), "planner.separation_vertical_ft = 300\n");
  const std::string label = "name = \"CAS-30-500-TPX\"";
  table.replace(table.find(label), label.size(), "name = \"H300\"");
  const Sweep edited = parse_sweep(sweep_text(table), "t.toml");
  nlohmann::json expected = resolve_logic_name("CAS-30-500-TPX").at("parameters");
  expected["planner.separation_vertical_m"] = 300 * units::ft;
  EXPECT_EQ(edited.logics.at(0).parameters, expected);
  EXPECT_EQ(logic_table_toml("none"), "# none as a [[logics]] table: paste it into a sweep; with any value changed, "
                                      "give it a\n# name of its own (a table named as a shorthand must be that "
                                      "shorthand).\n[[logics]]\nname = \"none\"\nkind = \"none\"\n");
  EXPECT_THROW(logic_table_toml("CAS-30-500-TXP"), std::invalid_argument);
}

TEST(LogicTables, StoredSweepJsonKeepsShorthandsAndTables) {
  const Sweep s = parse_sweep(sweep_text("logics = [\"CAS-30-500\", {name = \"H300\", kind = \"deliberative\", "
                                         "planner = {separation_vertical_ft = 300}}]"),
                              "t.toml");
  const std::string json = sweep_to_json(s);
  EXPECT_NE(json.find("\"logics\":[\"CAS-30-500\",{"), std::string::npos) << json.substr(0, 300);
  const Sweep back = sweep_from_json(json);
  EXPECT_EQ(back.logics, s.logics);
  EXPECT_EQ(nlohmann::json(back.job(7)).dump(), nlohmann::json(s.job(7)).dump());
}

// Every registry: keys and members unique, defaults valid, a unit suffix that says the unit.
TEST(ParameterRegistry, KeysNameTheirUnitsAndDefaultsAreValid) {
  const std::map<std::string, std::set<std::string>> suffixes = {
      {"ft", {"_ft"}}, {"NM", {"_nm"}}, {"kt", {"_kt"}}, {"ft/min", {"_ft_min"}}, {"ft/s", {"_ft_s"}},
      {"ft/s^2", {"_ft_s2"}}, {"deg", {"_deg"}}, {"deg/s", {"_deg_s"}}, {"s", {"_s"}}, {"Hz", {"_hz"}},
      {"m", {"_m"}}, {"m/s", {"_mps"}}, {"m/s^2", {"_mps2"}}, {"%", {"_pct"}}, {"rad", {"_rad"}}};
  auto check = [&](const auto& registry, const auto& defaults, const char* what) {
    std::set<std::string> keys, members;
    for (const auto& f : registry.fields()) {
      EXPECT_TRUE(keys.insert(f.key).second) << what << ": key " << f.key << " twice";
      EXPECT_TRUE(members.insert(f.member).second) << what << ": member " << f.member << " twice";
      EXPECT_EQ(f.check(f.get(defaults), ""), "") << what << ": the default of " << f.key;
      EXPECT_FALSE(f.doc.empty()) << what << ": " << f.key;
      // The suffix the unknown-key messages strip and name is the one the key ends with.
      const std::string own = f.unit.suffix;
      EXPECT_TRUE(own.empty() == (f.unit.name[0] == '\0')) << what << ": " << f.key;
      EXPECT_TRUE(own.empty() || (f.key.size() > own.size() && f.key.compare(f.key.size() - own.size(), own.size(), own) == 0))
          << what << ": " << f.key << " does not end with " << own;
      const auto it = suffixes.find(f.unit.name);
      if (it == suffixes.end()) continue;
      bool named = false;
      for (const std::string& s : it->second)
        named = named || (f.key.size() > s.size() && f.key.compare(f.key.size() - s.size(), s.size(), s) == 0);
      EXPECT_TRUE(named) << what << ": " << f.key << " is given in " << f.unit.name;
    }
    EXPECT_TRUE(registry.validate(defaults).empty()) << what;
  };
  check(baseline_registry(), BaselineParams{}, "baseline");
  check(deliberative_registry(), DeliberativeParams{}, "deliberative");
  check(surveillance_registry(), SurveillanceParams{}, "surveillance");
  check(intruder_registry(), IntruderParams{}, "intruder");
  check(condition_registry(), ConditionSpec{}, "condition");
  // JSON round trip of a non-default value set.
  DeliberativeParams p = DeliberativeParams::from_name("CAS-15-820-TPX~reactive+blind@1Hz");
  p.planner.separation_vertical_m = 91.44;
  p.tracker.anti_windup = AntiWindup::back_calculation;
  DeliberativeParams back;
  deliberative_registry().from_json(deliberative_registry().to_json(p), back, "test");
  EXPECT_EQ(deliberative_registry().to_json(back), deliberative_registry().to_json(p));
  EXPECT_EQ(back.name(), "CAS-15-820-TPX~reactive+blind@1Hz");
  EXPECT_THROW(deliberative_registry().from_json(nlohmann::json{{"planner.nonsense", 1}}, back, "test"),
               std::invalid_argument);
}

TEST(ParameterRegistry, DocsParametersMdIsCurrent) {
  std::ifstream in(std::string(CAFARM_SOURCE_DIR) + "/docs/parameters.md", std::ios::binary);
  ASSERT_TRUE(in) << "docs/parameters.md is missing";
  std::ostringstream text;
  text << in.rdbuf();
  EXPECT_TRUE(text.str() == parameters_markdown())
      << "docs/parameters.md is not what the registries say: regenerate it with\n"
         "  build/bin/cafarm logics --markdown > docs/parameters.md";
}

}  // namespace
}  // namespace cafarm
