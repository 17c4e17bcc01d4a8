#pragma once
// Builds a collision avoidance logic from its name, the way jobs and sweeps
// name them (common/sim/job.hpp). Allowed names:
//   "none"                    no logic: passes the nominal command through, never alerts
//                             (the unequipped run); updates every 0.1 s
//   "CAS-<t>-<d>"             the baseline of §3.6 with time threshold t [s] and
//                             distance threshold d [ft] (Table 4.4), at 10 Hz
//   "CAS-<t>-<d>@<rate>Hz"    the same at another update rate, e.g. "CAS-30-500@2Hz"
//   "CAS-<t>-<d>-TP"          the deliberative (trajectory-planning) logic of Chapter 6
//                             with the CAS-<t>-<d> detection, planning at 2 Hz, tracking at 10 Hz
//   "CAS-<t>-<d>-TP@<rate>Hz" the same with another planning rate (logic/deliberative/)
//   "CAS-<t>-<d>-TPX[@<rate>Hz]" the improved deliberative logic (every ingredient of
//                             Improvements on); "-TP+<i>..." / "-TPX~<i>..." switch single
//                             ingredients (DeliberativeParams::from_name)
// Numbers are digits with an optional decimal part, > 0. Anything else throws
// std::invalid_argument listing the allowed forms.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "logic/baseline/baseline_params.hpp"
#include "logic/deliberative/deliberative_params.hpp"
#include "logic/logic.hpp"

namespace cafarm {

// Values a name does not set (trigger zone, clear-of-conflict time, ...).
struct LogicDefaults {
  BaselineParams baseline;  // t_TH, R_TH and the rate come from the name
  DeliberativeParams deliberative;  // for "CAS-<t>-<d>-TP..." names: t_TH, R_TH and the planning rate from the name
};

// "none": the nominal command, no alert, no conflict ever.
class NoLogic : public CollisionAvoidanceLogic {
 public:
  explicit NoLogic(double update_period_s = 0.1) : period_s_(update_period_s) {}
  double update_period_s() const override { return period_s_; }
  LogicOutput update(const LogicInput& input) override;

 private:
  double period_s_;
};

std::unique_ptr<CollisionAvoidanceLogic> make_logic(const std::string& name, const LogicDefaults& defaults = {});

// Throws std::invalid_argument exactly when make_logic would, without building anything.
void validate_logic_name(const std::string& name, const LogicDefaults& defaults = {});

// Text of the allowed forms, for messages and --help.
const std::string& logic_name_forms();

// --- Logics as [[logics]] tables (docs/sweeps.md) ---
// A kind and its resolved parameters: for "baseline" and "deliberative" the
// JSON of baseline_registry() / deliberative_registry() (SI, every member);
// for "none" an empty object. A "plugin" is not made here: its job carries a
// PluginSpec (sim/job.hpp) and run_job loads it (logic/plugin/plugin_logic.hpp).
const std::vector<std::string>& logic_kinds();  // none, baseline, deliberative, plugin
std::unique_ptr<CollisionAvoidanceLogic> make_logic(const std::string& kind, const nlohmann::json& parameters);
// Throws std::invalid_argument exactly when make_logic would.
void validate_logic(const std::string& kind, const nlohmann::json& parameters);
// The resolved parameters of a shorthand name, as its table would carry them
// ({"kind", "parameters"}); what `cafarm logics --name` prints.
nlohmann::json resolve_logic_name(const std::string& name);

}  // namespace cafarm
