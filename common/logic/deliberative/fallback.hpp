#pragma once
// The improved deliberative logic's last resort (Improvements::fallback): when
// no candidate of the Plan Generator is safe (select_improved_plan), a small
// set of manoeuvre commands (the baseline's resolution, the emergency escape
// of eq. 3.6.15, hard turns, climbs and descents and their combinations) is
// judged on the host's *predicted response* to each (a kinematic model of the
// §3.4.3 autopilot with its Table 3.7 time constants and rate limits), not on
// the commanded velocity, and the one whose predicted path stays farthest from
// the NMAC cylinder around the linearly projected intruder is flown. Planner
// plans compete on their own trajectory.
//
// In:  host navigation state, intruder estimate (@frame N), the commands.
// Out: predicted trajectories, and the NMAC-normalised miss of a trajectory.
#include <vector>

#include "core/signals.hpp"
#include "logic/deliberative/deliberative_params.hpp"
#include "logic/deliberative/trajectory_manager.hpp"
#include "logic/deliberative/trajectory_tracker.hpp"

namespace cafarm {

// The host's response to a command held over `duration_s` (sampled every dt_s):
//   track:       chi-dot   = clamp(wrap(chi_c - chi) / tau_chi, +-chi-dot_max)
//   flight path: gamma-dot = clamp((gamma_c - gamma) / tau_gamma, +-gamma-dot_max),
//                gamma_c = atan2(Vv_c, Vg_c) with Vv_c within the vertical-speed limit
//   speed:       V-dot     = clamp((V_c - V) / tau_V, +-V-dot_max), V_c = |(Vg_c, Vv_c)|
// from the navigation velocity, integrated with the velocity's trapezoid.
PlannedTrajectory predict_host_response(double now_s, const HostNavigation& host, const ManoeuvreCommand& command,
                                        const ResponseModel& model, double duration_s, double dt_s);

// The fallback's manoeuvre commands in order: the baseline's resolution
// (`reactive`), the emergency escape (straight away from the intruder at the
// current speed, eq. 3.6.15), then turns of +-turn_rad from the current track at
// the current vertical speed, climb and descent at the vertical-speed limit on
// the current track, and the four turn-and-climb / turn-and-descend combinations.
std::vector<ManoeuvreCommand> fallback_commands(const HostNavigation& host, const EstimatedIntruder& intruder,
                                                const ManoeuvreCommand& reactive, const FallbackParams& params);

// min over tau in [0, horizon] (every dt) of max(r_H / R_n, |r_V| / H_n), the
// distance from the NMAC cylinder (R_n, H_n) in its own units: > 1 is a miss.
double nmac_normalised_miss(const PlannedTrajectory& host, double now_s, const EstimatedIntruder& intruder,
                            double radius_m, double height_m, double horizon_s, double dt_s);

}  // namespace cafarm
