#pragma once
// Sweep files: what a user writes to launch one experiment (docs/sweeps.md).
// A sweep names the encounter set (count, seed), the surveillance conditions
// and the logic configurations; it expands into count x conditions x logics jobs.
//
//   name = "table-4-5"
//   [encounters]
//   count = 3800        # 1 .. 10 000 000
//   seed = 1            # campaign seed, 0 .. 2^63-1
//   [simulation]
//   step_s = 0.1        # optional, (0, 0.5]
//   [[conditions]]
//   name = "cooperative-1"
//   field_of_regard = false
//   noise_level = 1.0   # kappa; noise is on when > 0 unless `noise` says otherwise
//   surveillance.sigma_north_ft = 100   # optional model parameters (docs/parameters.md)
//   logics = ["CAS-30-500", "CAS-15-500"]   # shorthand names, or tables:
//   [[logics]]
//   name = "TP-H300"
//   kind = "deliberative"   # none | baseline | deliberative | plugin (sweep/plugin_logic.hpp)
//   planner.separation_vertical_ft = 300
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "evaluation/digest.hpp"
#include "sim/job.hpp"

namespace cafarm {

// A sweep file was refused; what() names the file, the key and the allowed range.
class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The most jobs one campaign may have (parse_sweep refuses more, naming the count).
inline constexpr std::uint64_t kMaxSweepJobs = 50'000'000;

// One logic of a sweep: a shorthand name (kind empty: the name alone
// determines it, logic_factory.hpp), a [[logics]] table's kind and resolved
// parameters (logic_factory.hpp make_logic), or a plug-in (kind "plugin",
// parameters empty: Sweep::plugins holds its PluginSpec). A table that resolves to exactly
// the parameters of its own name as a shorthand is stored as that shorthand,
// so its jobs are the shorthand's, byte for byte.
struct SweepLogic {
  std::string name;
  std::string kind;
  nlohmann::json parameters;
  bool operator==(const SweepLogic&) const = default;
};

// How a sweep's jobs are numbered (docs/schema.md, `jobs.job`): condition-major,
// then logic, then encounter index: job = group * encounters + encounter,
// group = condition * logics + logic. The one place the rule is written.
struct JobNumbering {
  std::uint64_t logics = 1;
  std::uint64_t encounters = 1;
  std::uint64_t group(std::uint64_t job) const { return job / encounters; }
  std::uint64_t encounter(std::uint64_t job) const { return job % encounters; }
  std::uint64_t condition(std::uint64_t job) const { return group(job) / logics; }
  std::uint64_t logic(std::uint64_t job) const { return group(job) % logics; }
  std::uint64_t job(std::uint64_t group, std::uint64_t encounter) const { return group * encounters + encounter; }
  std::uint64_t group_of(std::uint64_t condition, std::uint64_t logic) const { return condition * logics + logic; }
};

struct Sweep {
  std::string name;
  std::uint64_t encounter_count = 0;
  std::uint64_t seed = 1;
  double step_s = 0.1;
  std::vector<ConditionSpec> conditions;
  std::vector<SweepLogic> logics;
  // The logics of kind "plugin", by name: their jobs carry the PluginSpec.
  std::map<std::string, PluginSpec> plugins;

  std::vector<std::string> logic_names() const;
  // Logic `l` resolved, {"kind", "parameters"}: a shorthand by its name
  // (logic_factory.hpp resolve_logic_name), a table as it is, a plug-in as
  // {"path", "sha256", "parameters"}; what the store keeps (schema_v5.sql).
  nlohmann::json resolved_logic(std::size_t l) const;
  // What the results digest covers beside the results (evaluation/digest.hpp):
  // the values Store::create_campaign writes into the campaign's rows.
  DigestLabels digest_labels() const;

  std::uint64_t job_count() const { return encounter_count * conditions.size() * logics.size(); }
  std::uint64_t group_count() const { return conditions.size() * logics.size(); }
  JobNumbering numbering() const { return {logics.size(), encounter_count}; }
  // Job number `job` of the expansion (numbering()).
  JobSpec job(std::uint64_t job) const;
};

// Part `index` of `count` of a campaign (`cafarm run --part K/N`; docs/farm.md,
// "A campaign bigger than one coordinator"): the encounters [first, end) of
// every (condition, logic), so each part holds a share of every group and
// its own metric table. The parts of one sweep are disjoint and together hold
// every job, numbered as in the whole campaign; `cafarm merge` joins their stores.
struct CampaignPart {
  std::uint64_t index = 1;  // 1 .. count
  std::uint64_t count = 1;
  std::uint64_t first_encounter(std::uint64_t encounters) const { return (index - 1) * encounters / count; }
  std::uint64_t end_encounter(std::uint64_t encounters) const { return index * encounters / count; }
  bool holds_encounter(std::uint64_t encounter, std::uint64_t encounters) const {
    return encounter >= first_encounter(encounters) && encounter < end_encounter(encounters);
  }
  // The jobs of the sweep in this part.
  std::uint64_t job_count(const Sweep& sweep) const {
    return (end_encounter(sweep.encounter_count) - first_encounter(sweep.encounter_count)) * sweep.group_count();
  }
  std::string text() const { return std::to_string(index) + "/" + std::to_string(count); }
  // 1 <= K <= N <= the encounter count: no part is empty.
  bool valid_for(std::uint64_t encounters) const { return index >= 1 && index <= count && count <= encounters; }
  // "encounters a..b", its first and last, for messages.
  std::string encounters_text(std::uint64_t encounters) const {
    return "encounters " + std::to_string(first_encounter(encounters)) + ".." + std::to_string(end_encounter(encounters) - 1);
  }
  bool operator==(const CampaignPart&) const = default;
};
// Reads "K/N" (1 <= K <= N <= the sweep's encounter count, so no part is
// empty); throws SweepError naming `field`, the text and the allowed range.
CampaignPart parse_campaign_part(std::string_view text, std::uint64_t encounter_count, std::string_view field);

// Parses and validates a sweep; throws SweepError. `origin` names the source
// in messages. Plug-in logics are left as written (no file is read):
// load_sweep resolves them (resolve_plugin_logics, sweep/plugin_logic.hpp).
Sweep parse_sweep(std::string_view toml_text, std::string_view origin);
// Reads, parses and validates a sweep file; a plug-in's relative path is
// taken against the file's folder, and every plug-in is loaded once and its
// SHA-256 recorded.
Sweep load_sweep(const std::string& path);

// Throws SweepError when a job spec of the sweep is longer than a worker
// reads (kMaxJobSpecText), naming the logic and condition. parse_sweep and
// resolve_plugin_logics call it.
void check_job_spec_sizes(const Sweep& sweep, std::string_view origin);

// Canonical JSON of a sweep (stored with a campaign, so `resume` needs no file).
std::string sweep_to_json(const Sweep& sweep);
Sweep sweep_from_json(const std::string& json);

}  // namespace cafarm
