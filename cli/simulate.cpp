// `cafarm simulate`: runs encounters in this process (no DDS, no database).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "progress.hpp"
#include "core/data_dir.hpp"
#include "core/printable.hpp"
#include "evaluation/subsets.hpp"
#include "logic/logic_factory.hpp"
#include "sim/in_process.hpp"
#include "sweep/plugin_logic.hpp"
#include "sweep/sweep.hpp"

namespace cafarm::cli {

void print_error(const std::string& message) {
  // Line by line: a message's own line breaks stay, every other control character is escaped.
  std::string text;
  for (std::size_t start = 0;;) {
    const std::size_t end = message.find('\n', start);
    text += printable(message.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    text += '\n';
    start = end + 1;
  }
  std::cerr << "cafarm: error: " << text << "\n";
}

namespace {

struct SimulateOptions {
  std::string sweep_file;
  std::uint64_t encounters = 3800;
  std::uint64_t seed = 1;
  std::string logic = "none";
  double noise_level = 0.0;
  bool field_of_regard = false;
  int threads = 1;
  bool json = false;
  bool digest = false;
  bool quiet = false;
  std::string results_file;  // --results: one JSON line per job (spec and result or error)
  std::string plugin;        // --plugin: a plug-in logic's file (docs/plugins.md); --logic is then its name
  std::string plugin_parameters = "{}";  // --plugin-parameters: a JSON object for its create()
};

// Manoeuvring counts of the original trajectories (thesis Table 4.2).
struct ManoeuvreCounts {
  std::uint64_t turning = 0, horizontally_accelerating = 0, vertically_accelerating = 0, manoeuvring = 0;
  void add(bool turning_now, bool horizontal, bool vertical) {
    turning += turning_now;
    horizontally_accelerating += horizontal;
    vertically_accelerating += vertical;
    manoeuvring += (turning_now || horizontal || vertical);
  }
  nlohmann::json json() const {
    return {{"turning", turning},
            {"horizontally_accelerating", horizontally_accelerating},
            {"vertically_accelerating", vertically_accelerating},
            {"manoeuvring", manoeuvring}};
  }
};

Sweep sweep_from_flags(const SimulateOptions& o) {
  try {
    check_logic_name_length(o.logic);  // before it is spliced into a TOML line
  } catch (const std::invalid_argument& e) {
    throw SweepError(std::string("--logic: ") + e.what());
  }
  std::string toml = "name = \"simulate\"\n[encounters]\ncount = " + std::to_string(o.encounters) +
                     "\nseed = " + std::to_string(o.seed) + "\n[[conditions]]\nname = \"command-line\"\n" +
                     "field_of_regard = " + (o.field_of_regard ? "true" : "false") + "\nnoise_level = " +
                     std::to_string(o.noise_level) + "\n" + "logics = [\"" + o.logic + "\"]\n";
  if (!o.plugin.empty()) {
    // A [[logics]] table of kind "plugin", its file and parameters set after parsing (no quoting of either in TOML).
    toml = "name = \"simulate\"\n[encounters]\ncount = " + std::to_string(o.encounters) + "\nseed = " +
           std::to_string(o.seed) + "\n[[conditions]]\nname = \"command-line\"\nfield_of_regard = " +
           (o.field_of_regard ? "true" : "false") + "\nnoise_level = " + std::to_string(o.noise_level) +
           "\n[[logics]]\nname = \"" + o.logic + "\"\nkind = \"plugin\"\npath = \"set below\"\n";
    Sweep sweep;
    try {
      sweep = parse_sweep(toml, "command line");
    } catch (const SweepError& e) {
      const std::string what = e.what();
      const std::string key = "'logics[0].name' = ";
      const auto at = what.find(key);
      throw SweepError("--logic (the plug-in's name): " + (at == std::string::npos ? what : what.substr(at + key.size())));
    }
    PluginSpec& plugin = sweep.plugins.at(o.logic);
    plugin.path = o.plugin;
    const nlohmann::json parameters = nlohmann::json::parse(o.plugin_parameters, nullptr, false);
    if (!parameters.is_object())
      throw SweepError("--plugin-parameters: " + o.plugin_parameters.substr(0, 80) + " is not a JSON object");
    plugin.parameters_json = parameters.dump();
    if (plugin.parameters_json.size() > kMaxPluginParametersLength)
      throw SweepError("--plugin-parameters: " + std::to_string(plugin.parameters_json.size()) +
                       " characters of JSON, allowed at most " + std::to_string(kMaxPluginParametersLength));
    resolve_plugin_logics(sweep, ".", "--plugin");
    return sweep;
  }
  // Top-level keys must precede tables in TOML: move `logics` up front.
  const auto at = toml.find("logics = ");
  const std::string logics = toml.substr(at);
  toml = logics + toml.substr(0, at);
  try {
    return parse_sweep(toml, "command line");
  } catch (const SweepError& e) {
    // The flags are range-checked by CLI11; what is left is the logic name.
    const std::string what = e.what();
    const auto at = what.find("logic name");
    throw SweepError("--logic: " + (at == std::string::npos ? what : what.substr(at)));
  }
}

// --results: one line per job in job order, {"job", "spec", "result", "route_deviation"} or {"job", "spec", "error"},
// for analyses the metric table does not give (miss-distance quantiles, first-alert geometry).
void write_job_line(std::ofstream& out, const Sweep& sweep, std::uint64_t job, const JobOutcome& outcome) {
  nlohmann::json line = {{"job", job}, {"spec", sweep.job(job)}};
  if (outcome.error.empty()) {
    line["result"] = result_output_json(outcome.result);  // null where the run has no value
    const RouteDeviation& d = outcome.deviation;
    // How far the avoidance took the host from its route (null without an alert).
    line["route_deviation"] = d.alert ? nlohmann::json{{"mean_m", d.mean_m}, {"max_m", d.max_m},
                                                        {"mean_vertical_m", d.mean_vertical_m}}
                                      : nlohmann::json(nullptr);
  } else {
    line["error"] = outcome.error;
  }
  out << line.dump() << "\n";
}

int run(const SimulateOptions& o, bool sweep_mode) {
  data_location();  // no data, no job: say so once, before any (core/data_dir.hpp)
  const Sweep sweep = sweep_mode ? load_sweep(o.sweep_file) : sweep_from_flags(o);
  InProcessOptions run_options;
  run_options.threads = o.threads;
  run_options.route_deviation = !o.results_file.empty();
  // Progress on stderr (progress.hpp); stdout keeps only the result.
  ProgressLine progress("simulate", "jobs", o.quiet);
  run_options.progress = [&progress](std::uint64_t done, std::uint64_t total, std::optional<double> eta_s) {
    if (done < total) progress.update(done, total, eta_s);
  };
  std::ofstream results;
  if (!o.results_file.empty()) {
    results.open(o.results_file);
    if (!results) throw std::runtime_error("--results: cannot open " + o.results_file + " for writing");
  }
  // Error bars of the sensitivity curves: 4 random subsets (§4.4.2), for the sweep's table.
  constexpr int kSubsets = 4;
  OutcomeTally tally(sweep,
                     sweep_mode && !o.digest ? random_subsets(sweep.seed, sweep.encounter_count, kSubsets)
                                             : std::vector<int>{},
                     kSubsets);
  ManoeuvreCounts host, intruder;
  std::uint64_t neither = 0;
  // Each outcome is counted, hashed and written as it comes, in job order: nothing grows with the job count.
  run_sweep_in_process(sweep, run_options, [&](std::uint64_t job, const JobOutcome& outcome) {
    tally.add(job, outcome);
    if (results.is_open()) write_job_line(results, sweep, job, outcome);
    if (!outcome.error.empty()) {
      progress.message("cafarm: job " + std::to_string(job) + " failed: " + printable(outcome.error));
      return;
    }
    const JobResult& r = outcome.result;
    host.add(r.host_turning, r.host_horizontally_accelerating, r.host_vertically_accelerating);
    intruder.add(r.intruder_turning, r.intruder_horizontally_accelerating, r.intruder_vertically_accelerating);
    const bool host_man = r.host_turning || r.host_horizontally_accelerating || r.host_vertically_accelerating;
    const bool intr_man = r.intruder_turning || r.intruder_horizontally_accelerating || r.intruder_vertically_accelerating;
    neither += !host_man && !intr_man;
  });
  progress.finish(sweep.job_count());
  if (results.is_open() && !results.flush()) throw std::runtime_error("--results: writing " + o.results_file + " failed");
  const std::uint64_t failed = tally.failed();
  if (o.digest) {
    std::cout << tally.digest() << "\n";
    return failed == 0 ? 0 : 3;  // README "Exit status": finished with failed jobs
  }
  const std::vector<OutcomeCounts>& counts = tally.counts();
  nlohmann::json out;
  if (sweep_mode) {
    out["sweep"] = sweep.name;
    out["results"] = nlohmann::json::array();
    const auto& by_subset = tally.by_subset();
    for (std::size_t c = 0; c < sweep.conditions.size(); ++c)
      for (std::size_t l = 0; l < sweep.logics.size(); ++l) {
        nlohmann::json row = metrics_row(counts[c * sweep.logics.size() + l]);
        row["subset_sd"] = to_json(subset_spread(by_subset[c * sweep.logics.size() + l]));
        row["condition"] = sweep.conditions[c].name;
        row["logic"] = sweep.logics[l].name;
        out["results"].push_back(row);
      }
  } else {
    const OutcomeCounts& c = counts.front();
    out = metrics_row(c);
    out["logic"] = o.logic;
    out["host"] = host.json();
    out["intruder"] = intruder.json();
    out["both_not_manoeuvring"] = neither;
    out["seed"] = o.seed;
  }
  out["failed_jobs"] = failed;
  if (o.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    // The metric table of `cafarm report` (evaluation/metrics.hpp): one format for both.
    std::vector<nlohmann::json> rows;
    if (sweep_mode) {
      rows.assign(out["results"].begin(), out["results"].end());
    } else {
      rows.push_back(out);
      rows.back()["condition"] = sweep.conditions.front().name;
    }
    std::cout << format_metric_table(rows);
    if (!sweep_mode)
      for (const char* who : {"intruder", "host"})
        std::printf("%-9s turning %llu, horizontally accelerating %llu, vertically accelerating %llu, manoeuvring %llu\n",
                    who, out[who]["turning"].get<unsigned long long>(),
                    out[who]["horizontally_accelerating"].get<unsigned long long>(),
                    out[who]["vertically_accelerating"].get<unsigned long long>(),
                    out[who]["manoeuvring"].get<unsigned long long>());
  }
  return failed == 0 ? 0 : 3;  // README "Exit status": finished with failed jobs
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* sim = app.add_subcommand(
      "simulate",
      "Run encounters in this process, no bus or database.\n"
      "Either a set of encounters under one condition and logic, or a whole sweep file.\n"
      "Examples:\n"
      "  cafarm simulate --encounters 3800 --seed 1 --logic none --json\n"
      "  cafarm simulate --sweep examples/thesis/table-4-5.toml --threads 2 --json");
  sim->add_option("--sweep", options->sweep_file, "Sweep file (TOML, docs/sweeps.md)")->check(CLI::ExistingFile);
  sim->add_option("--encounters", options->encounters, "Number of encounters, 1..10000000 (default 3800)")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{10'000'000}));
  sim->add_option("--seed", options->seed, "Campaign seed, 0..2^63-1 (default 1)")
      ->check(CLI::Range(std::uint64_t{0}, std::uint64_t{9'223'372'036'854'775'807ULL}));
  sim->add_option("--logic", options->logic, std::string("Logic (default none); ") + logic_name_forms());
  sim->add_option("--plugin", options->plugin,
                  "Run a plug-in logic (a .so with the C ABI of cafarm/logic_plugin.h, docs/plugins.md) instead of a "
                  "built-in one; --logic then names it (default: the file's name)")
      ->check(CLI::ExistingFile);
  sim->add_option("--plugin-parameters", options->plugin_parameters,
                  "The plug-in's parameters, a JSON object handed to its create() (default {})");
  sim->add_option("--noise-level", options->noise_level, "Tracker error level kappa, 0..100 (default 0)")
      ->check(CLI::Range(0.0, 100.0));
  sim->add_flag("--field-of-regard", options->field_of_regard, "Limit surveillance to the field of regard");
  sim->add_option("--threads", options->threads, "Worker threads, 1..256 (default 1)")->check(CLI::Range(1, 256));
  sim->add_flag("--json", options->json, "Print one JSON object");
  sim->add_flag("--digest", options->digest, "Print only the SHA-256 digest of the results");
  sim->add_flag("--quiet", options->quiet,
                "No progress line on stderr (otherwise: updated in place on a terminal, a line every 10 s elsewhere)");
  sim->add_option("--results", options->results_file,
                  "Also write every job's spec and result (or error) and its route deviation to FILE, one JSON object per line, in job order");
  sim->callback([options, sim] {
    const bool sweep_mode = !options->sweep_file.empty();
    if (sweep_mode && (sim->count("--encounters") || sim->count("--seed") || sim->count("--logic") ||
                       sim->count("--noise-level") || sim->count("--field-of-regard") || sim->count("--plugin") ||
                       sim->count("--plugin-parameters")))
      throw CLI::ValidationError("--sweep", "cannot be combined with --encounters/--seed/--logic/--noise-level/--field-of-regard/--plugin/--plugin-parameters");
    if (sim->count("--plugin-parameters") && !sim->count("--plugin"))
      throw CLI::ValidationError("--plugin-parameters", "needs --plugin");
    if (!options->plugin.empty() && !sim->count("--logic"))
      options->logic = std::filesystem::path(options->plugin).stem().string();
    const int code = run(*options, sweep_mode);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace cafarm::cli
