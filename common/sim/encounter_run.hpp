#pragma once
// The closed loop of one encounter run, wired in one readable function in the
// order of the thesis's Figure 3.1:
//   encounter (nominal commands) -> host aircraft and intruder
//   -> surveillance and tracking -> collision avoidance logic -> host aircraft.
// The same function runs the unequipped run (no logic: the host flies the
// nominal commands) and the equipped run.
#include <vector>

#include "core/random.hpp"
#include "encounter/encounter.hpp"
#include "host/host.hpp"
#include "intruder/intruder.hpp"
#include "logic/logic.hpp"
#include "surveillance/surveillance.hpp"

namespace cafarm {

// NMAC: horizontal separation < 500 ft and vertical < 100 ft at the same time (§4.2.1).
struct NmacVolume {
  double horizontal_m = 500.0 * units::ft;
  double vertical_m = 100.0 * units::ft;
};

// What one run produced, for the outcome classification (Table 4.1) and the
// features of §4.3.1.
struct RunSummary {
  bool nmac = false;
  double min_horizontal_m = 0.0;  // horizontal separation at its minimum over the window [m]
  double min_vertical_m = 0.0;    // vertical separation at that instant [m]
  bool alert = false;             // the logic alerted at least once
  double first_alert_s = -1.0;
  HostNavigation host_at_first_alert;
  IntruderTruth intruder_at_first_alert;
  int conflicts = 0;              // N_con
  bool clear_of_conflict = true;  // delta_CoC
  double feedback_availability = 0.0;  // lambda_ava (eq. 4.3.1)
  double feedback_error = 0.0;         // lambda_err (eq. 4.3.2-4.3.4)
};

// One sample of a run's time history (for plots and `cafarm trace`).
struct RunSample {
  double time_s;
  HostNavigation host;
  IntruderTruth intruder;
  Track track;        // empty (no_track) in the unequipped run
  LogicOutput logic;  // the decision held at this step; in the unequipped run only .command (the nominal)
  ManoeuvreCommand nominal;  // the encounter model's command for this instant
  ManoeuvreCommand flown;    // what the host autopilot tracks over the next step
};

// A run's time history: every step, and the planning logic's plans (RunTrace
// is filled by run_encounter when asked).
struct RunTrace {
  std::vector<RunSample> steps;
  std::vector<PlanSnapshot> plans;  // at each planning update that selected what to fly
};

// What run_job (sim/job.hpp) hands out when asked for a trace.
struct JobTrace {
  Encounter encounter;
  std::vector<RunSample> unequipped;  // every step of the unequipped run
  std::vector<RunSample> equipped;    // every step of the equipped run (= unequipped for logic "none")
  std::vector<PlanSnapshot> plans;    // the equipped run's plans (planning logics only)
};

struct RunModels {
  const HostAircraft& host;
  const IntruderModel& intruder;
  const SurveillanceModel* surveillance;  // nullptr for the unequipped run
};

struct RunStreams {
  RandomStream* surveillance_noise = nullptr;    // eq. 3.5.13
  RandomStream* intruder_disturbance = nullptr;  // eq. 3.3.2, nullptr when the switch is off
};

// Simulates [0, window end] s with a fixed step. `logic` is nullptr for the
// unequipped run. `trace`, when given, receives every step (and the plans).
// `commands`, when given, memoises the nominal commands of the encounter's
// time grid: the first run with it fills it, later runs of the same encounter
// and step read it back (the values are exactly those nominal_command()
// returns; it only saves the look-ups). The caller keeps it tied to one
// encounter; it is refilled when the step or the length differs.
struct NominalCommandCache {
  double step_s = 0.0;
  std::vector<ManoeuvreCommand> host;      // nominal_command(host_nominal, k step_s), k = 0..steps
  std::vector<ManoeuvreCommand> intruder;  // nominal_command(intruder_nominal, k step_s + step_s), k = 0..steps-1
  bool filled = false;
};
RunSummary run_encounter(const Encounter& encounter, const RunModels& models, CollisionAvoidanceLogic* logic,
                         RunStreams streams, double step_s, RunTrace* trace = nullptr,
                         NominalCommandCache* commands = nullptr);

}  // namespace cafarm
