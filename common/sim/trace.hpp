#pragma once
// The time history of one job in the formats `cafarm trace` writes
// (docs/trace.md). A trace is made by re-running the job (run_job with a
// JobTrace): jobs are stateless, so it is exactly the job that was stored.
//
// Axes: positions and velocities are @frame N (north, east, down) in metres and
// m/s, as everywhere inside cafarm; the DAIDALUS export converts them to its
// Euclidean frame (x east, y north, z up).
#include <iosfwd>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/encounter_run.hpp"
#include "sim/job.hpp"

namespace cafarm {

// Which runs a trace holds.
enum class TraceRuns : std::uint8_t { both, unequipped, equipped };

// CSV, one row per simulation step: a `run` column (unequipped / equipped),
// then the columns of trace_csv_columns(). Values the step does not have (the
// track estimate without a track, the logic in the unequipped run) are empty.
void write_trace_csv(std::ostream& out, const JobTrace& trace, TraceRuns runs);
// The plans of a planning logic, one row per plan sample: the update time,
// what was flown, the sample time, the planned host and predicted intruder
// positions, the protected volume's semi-axes (eq. 5.2.9-5.2.11).
void write_plans_csv(std::ostream& out, const JobTrace& trace);
// Everything in one object: the spec, the result, the encounter's summary,
// the steps of the runs asked for (column arrays), and the plans.
nlohmann::json trace_json(const JobSpec& spec, const JobResult& result, const JobTrace& trace, TraceRuns runs);
// DAIDALUS scenario text (a names line, a units line, then at each time the
// ownship's row and the intruder's) of one run, every `step_s` seconds (a
// multiple of the simulation step).
void write_trace_daa(std::ostream& out, const JobTrace& trace, bool equipped, double step_s,
                     double simulation_step_s);

// What a trace itself shows of the run, computed from its steps alone (the
// check that a trace is the stored job: trace_summary(...) must match the
// stored result's outcome, separations and first alert).
struct TraceSummary {
  bool nmac = false;
  bool alert = false;
  double first_alert_s = -1.0;
  double min_horizontal_m = 0.0;  // at the step of least horizontal separation
  double min_vertical_m = 0.0;    // at that step
};
TraceSummary trace_summary(const std::vector<RunSample>& steps);

// The cost of the avoidance in flown distance: how far the equipped host is
// from where it would have been (the unequipped run), from the first alert to
// the end of the window. Not part of JobResult (it is a diagnostic, not in the
// digest); `cafarm simulate --results` writes it per job.
struct RouteDeviation {
  bool alert = false;      // false: the runs never differ, nothing to measure
  double mean_m = 0.0;     // mean |p_equipped - p_unequipped| over [first alert, end] [m]
  double max_m = 0.0;      // its maximum [m]
  double mean_vertical_m = 0.0;  // mean |d_equipped - d_unequipped| [m]
};
RouteDeviation route_deviation(const JobTrace& trace);

const char* logic_mode_name(LogicMode mode);
const char* track_status_name(TrackStatus status);

}  // namespace cafarm
