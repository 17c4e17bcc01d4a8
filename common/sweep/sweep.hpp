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
//   logics = ["CAS-30-500", "CAS-15-500"]   ... or [[logics]] tables of
//   kind = "plugin" (sweep/plugin_logic.hpp, docs/plugins.md)
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sim/job.hpp"

namespace cafarm {

// A sweep file was refused; what() names the file, the key and the allowed range.
class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The most jobs one campaign may have (parse_sweep refuses more, naming the count).
inline constexpr std::uint64_t kMaxSweepJobs = 50'000'000;

struct Sweep {
  std::string name;
  std::uint64_t encounter_count = 0;
  std::uint64_t seed = 1;
  double step_s = 0.1;
  std::vector<ConditionSpec> conditions;
  std::vector<std::string> logics;
  // The logics of `logics` that are plug-ins, by name (their jobs carry it).
  std::map<std::string, PluginSpec> plugins;

  std::uint64_t job_count() const { return encounter_count * conditions.size() * logics.size(); }
  // Job number `job` of the expansion, ordered condition-major, then logic,
  // then encounter index: job = (c * logics + l) * encounters + i.
  JobSpec job(std::uint64_t job) const;
};

// Parses and validates a sweep; throws SweepError. `origin` names the source
// in messages. Plug-in logics are left as written (no file is read):
// load_sweep resolves them (resolve_plugin_logics, sweep/plugin_logic.hpp).
Sweep parse_sweep(std::string_view toml_text, std::string_view origin);
// Reads, parses and validates a sweep file; a plug-in's relative path is
// taken against the file's folder, and every plug-in is loaded once and its
// SHA-256 recorded.
Sweep load_sweep(const std::string& path);

// Canonical JSON of a sweep (stored with a campaign, so `resume` needs no file).
std::string sweep_to_json(const Sweep& sweep);
Sweep sweep_from_json(const std::string& json);

}  // namespace cafarm
