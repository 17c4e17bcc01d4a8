// `cafarm trace`: re-runs one job and writes its time history (docs/trace.md).
// A job is stateless, so its re-run is exactly the job a campaign stored; when
// it comes from a store, the trace checks that (the canonical result must be
// byte-identical) and fails loudly otherwise.
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "core/data_dir.hpp"
#include "evaluation/digest.hpp"
#include "sim/trace.hpp"
#include "sweep/sweep.hpp"
#ifdef CAFARM_WITH_FARM
#include "farm_commands.hpp"
#include "store.hpp"
#endif

namespace cafarm::cli {

namespace {

struct TraceOptions {
  std::string sweep_file;
  std::uint64_t encounter = 0;
  std::string condition, logic;
  std::string db_file;
  std::int64_t campaign = 0;
  std::uint64_t job = 0;
  std::string format = "csv";
  std::string runs = "both";
  std::string output_file;  // default stdout
  std::string plans_file;
  double daa_step_s = 1.0;
};

std::string allowed_names(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

JobSpec spec_from_sweep(const TraceOptions& o) {
  const Sweep sweep = load_sweep(o.sweep_file);
  std::vector<std::string> conditions;
  for (const auto& c : sweep.conditions) conditions.push_back(c.name);
  std::size_t c = 0, l = 0;
  while (c < conditions.size() && conditions[c] != o.condition) ++c;
  if (c == conditions.size())
    throw CLI::ValidationError("--condition", "'" + o.condition + "' is not in " + o.sweep_file +
                                                  "; allowed: " + allowed_names(conditions));
  while (l < sweep.logics.size() && sweep.logics[l].name != o.logic) ++l;
  if (l == sweep.logics.size())
    throw CLI::ValidationError("--logic", "'" + o.logic + "' is not in " + o.sweep_file +
                                              "; allowed: " + allowed_names(sweep.logic_names()));
  if (o.encounter >= sweep.encounter_count)
    throw CLI::ValidationError("--encounter", std::to_string(o.encounter) + ": allowed 0.." +
                                                  std::to_string(sweep.encounter_count - 1));
  const JobNumbering n = sweep.numbering();
  return sweep.job(n.job(n.group_of(c, l), o.encounter));
}

TraceRuns runs_from(const std::string& name) {
  if (name == "equipped") return TraceRuns::equipped;
  if (name == "unequipped") return TraceRuns::unequipped;
  return TraceRuns::both;
}

int run(const TraceOptions& o) {
  data_location();  // no data, no job (core/data_dir.hpp)
  JobSpec spec;
  std::optional<std::string> stored_canonical;
  std::string stored_by;
  if (!o.db_file.empty()) {
#ifdef CAFARM_WITH_FARM
    const store::Store s(o.db_file, store::Store::Mode::read_only);
    const std::int64_t id = pick_campaign(s, o.campaign, false);
    const store::CampaignInfo info = s.campaign(id);
    if (o.job >= info.job_count)
      throw CLI::ValidationError("--job", std::to_string(o.job) + ": allowed 0.." + std::to_string(info.job_count - 1) +
                                              " (campaign " + std::to_string(id) + ")");
    spec = info.sweep.job(o.job);
    const auto stored = s.stored_result(id, o.job);
    if (!info.holds_job(o.job)) {
      std::cerr << "cafarm: note: job " << o.job << " is not in part " << info.part->text() << " of its sweep that campaign "
                << id << " holds (" << info.part->encounters_text(info.sweep.encounter_count)
                << "): traced from its spec, with no stored result to compare\n";
    } else if (!stored) {
      std::cerr << "cafarm: note: job " << o.job << " of campaign " << id << " has no stored result yet\n";
    } else if (!stored->ok) {
      std::cerr << "cafarm: note: job " << o.job << " failed on worker " << stored->worker_id << ": " << stored->error
                << "\n";
    } else {
      stored_canonical = canonical_result(stored->result);
      stored_by = stored->worker_id;
    }
#else
    throw CLI::ValidationError("--db", "this cafarm was built without the farm (CAFARM_BUILD_FARM=OFF)");
#endif
  } else {
    spec = spec_from_sweep(o);
  }

  JobTrace trace;
  const JobResult result = run_job(spec, &trace);
  if (stored_canonical && canonical_result(result) != *stored_canonical) {
    print_error("the trace of job " + std::to_string(o.job) + " does not reproduce its stored result (stored by " +
                stored_by + "): the store or this binary differs from the one that ran it");
    return 1;
  }

  std::ofstream file;
  if (!o.output_file.empty()) {
    file.open(o.output_file);
    if (!file) throw std::runtime_error("--output: cannot open " + o.output_file + " for writing");
  }
  std::ostream& out = o.output_file.empty() ? std::cout : file;
  const TraceRuns runs = runs_from(o.runs);
  if (o.format == "csv") {
    write_trace_csv(out, trace, runs);
  } else if (o.format == "json") {
    out << trace_json(spec, result, trace, runs).dump() << "\n";
  } else {
    write_trace_daa(out, trace, runs != TraceRuns::unequipped, o.daa_step_s, spec.step_s);
  }
  if (!out.flush()) throw std::runtime_error("writing the trace failed");
  if (!o.plans_file.empty()) {
    std::ofstream plans(o.plans_file);
    if (!plans) throw std::runtime_error("--plans: cannot open " + o.plans_file + " for writing");
    write_plans_csv(plans, trace);
    if (!plans.flush()) throw std::runtime_error("--plans: writing " + o.plans_file + " failed");
  }
  std::cerr << "cafarm: trace of encounter " << spec.encounter_index << ", " << spec.condition.name << ", "
            << spec.logic << ": outcome " << outcome_name(result.outcome) << ", " << trace.plans.size() << " plans"
            << (stored_canonical ? ", identical to the stored result" : "") << "\n";
  return 0;
}

}  // namespace

void add_trace_command(CLI::App& app) {
  auto o = std::make_shared<TraceOptions>();
  CLI::App* cmd = app.add_subcommand(
      "trace",
      "Re-run one job and write its time history (docs/trace.md).\n"
      "Examples:\n"
      "  cafarm trace --sweep examples/thesis/table-6-3.toml --encounter 17 --condition cooperative-0 \\\n"
      "               --logic CAS-30-500-TP --format json --output e17.json\n"
      "  cafarm trace --db campaign.db --job 1234 --format daa --output job1234.daa");
  cmd->add_option("--sweep", o->sweep_file, "Sweep file the job belongs to")->check(CLI::ExistingFile);
  cmd->add_option("--encounter", o->encounter, "Encounter index in the sweep (0-based)");
  cmd->add_option("--condition", o->condition, "Condition name in the sweep");
  cmd->add_option("--logic", o->logic, "Logic name in the sweep");
  cmd->add_option("--db", o->db_file, "Campaign store the job was run in")->check(CLI::ExistingFile);
  cmd->add_option("--campaign", o->campaign, "Campaign id (default: the latest)")->check(CLI::PositiveNumber);
  cmd->add_option("--job", o->job, "Job number in the campaign");
  cmd->add_option("--format", o->format, "csv (default), json or daa (DAIDALUS scenario)")
      ->check(CLI::IsMember({"csv", "json", "daa"}));
  cmd->add_option("--run", o->runs, "both (default), equipped or unequipped; daa writes one run (equipped unless unequipped)")
      ->check(CLI::IsMember({"both", "equipped", "unequipped"}));
  cmd->add_option("--output", o->output_file, "Write to FILE (default: standard output)");
  cmd->add_option("--plans", o->plans_file, "Also write the planning logic's plans and protected volumes as CSV to FILE");
  cmd->add_option("--daa-step", o->daa_step_s, "Time step of the daa rows [s], a multiple of the simulation step (default 1)")
      ->check(CLI::Range(0.01, 60.0));
  cmd->callback([o, cmd] {
    const bool from_db = cmd->count("--db") > 0;
    const bool from_sweep = cmd->count("--sweep") > 0;
    if (from_db == from_sweep) throw CLI::ValidationError("--db/--sweep", "give exactly one of them");
    if (from_db && (cmd->count("--encounter") || cmd->count("--condition") || cmd->count("--logic")))
      throw CLI::ValidationError("--db", "selects a job with --job (and --campaign), not --encounter/--condition/--logic");
    if (from_db && !cmd->count("--job")) throw CLI::ValidationError("--job", "required with --db");
    if (from_sweep && (!cmd->count("--encounter") || !cmd->count("--condition") || !cmd->count("--logic")))
      throw CLI::ValidationError("--sweep", "needs --encounter, --condition and --logic");
    if (from_sweep && (cmd->count("--job") || cmd->count("--campaign")))
      throw CLI::ValidationError("--job/--campaign", "select from a store (--db), not from a sweep");
    const int code = run(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace cafarm::cli
