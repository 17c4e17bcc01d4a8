#pragma once
// The collision avoidance logic interface (thesis Figure 3.1, step 4; §3.6 and
// Chapter 6). A logic object holds the state of one encounter run and is made
// fresh for each run (a worker keeps nothing between jobs). It is called every
// update_period_s() of simulation time with what the host knows, and answers
// with the manoeuvre command the host flies until the next update.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/signals.hpp"

namespace cafarm {

// States of the baseline's state machine (Figure 3.18); other logics map their
// own modes onto these for the outcome features.
enum class LogicMode : std::uint8_t {
  conflict_detection = 0,
  conflict_resolution = 1,
  conflict_clearance = 2,
  estimated_conflict_resolution = 3,
};

struct LogicInput {
  double time_s = 0.0;         // simulation time in the encounter window [s]
  HostNavigation host;         // x_nav (eq. 3.4.12)
  Track track;                 // tracker output; status no_track means nothing is known
  ManoeuvreCommand nominal;    // the encounter model's command for this instant (eq. 3.2.4)
};

struct LogicOutput {
  ManoeuvreCommand command;    // tracked until the next update unless mode is conflict_detection (then the live nominal)
  LogicMode mode = LogicMode::conflict_detection;
  bool alert = false;          // an alert is active at this update (a conflict is being resolved)
  bool resolving = false;      // between conflict detection k_cd and clearance k_cc (eq. 4.3.1)
  int conflicts_detected = 0;  // N_con so far (§4.3.1)
  bool all_cleared = true;     // every detected conflict has been cleared (delta_CoC)
  // The intruder state the logic used at this update (the track, or the
  // conflict picture's linear extrapolation while the track is invalid), for
  // the feedback error lambda_err (eq. 4.3.2-4.3.4). Meaningless when
  // has_intruder_estimate is false.
  bool has_intruder_estimate = false;
  Vec3 intruder_position_m = Vec3::Zero();    // [m] @frame N
  Vec3 intruder_velocity_mps = Vec3::Zero();  // [m/s] @frame N
};

// What a planning logic means to fly, as seen at one planning update, for
// `cafarm trace` and its pictures (not part of any result): the host's
// planned (or predicted) positions and the protected volume around the
// intruder as the logic predicts it (eq. 5.2.9-5.2.11).
struct PlanSnapshotSample {
  double t_s = 0.0;                        // absolute simulation time [s]
  Vec3 host_position_m = Vec3::Zero();     // planned host position @frame N
  Vec3 intruder_position_m = Vec3::Zero(); // predicted intruder position @frame N
  double volume_horizontal_m = 0.0;        // semi-axis a of the protected volume there [m]
  double volume_vertical_m = 0.0;          // semi-axis b [m]
};
struct PlanSnapshot {
  double time_s = 0.0;  // the planning update [s]
  std::string flown;    // what is flown from here: "plan", "reactive" (the baseline's resolution) or "command"
  std::string source;   // where a flown plan came from: "planner", "straight_line"; empty otherwise
  std::vector<PlanSnapshotSample> samples;
};

// Logic names are short ("CAS-30-500-TPX~reactive@5Hz"); a longer one is
// refused before any parsing (a 100,000-digit name overflowed the stack of
// std::regex_match, issue 13), naming the limit and only the name's start.
inline constexpr std::size_t kMaxLogicNameLength = 128;
inline void check_logic_name_length(const std::string& name) {
  if (name.size() <= kMaxLogicNameLength) return;
  throw std::invalid_argument("logic name \"" + name.substr(0, 40) + "...\" (" + std::to_string(name.size()) +
                              " characters): allowed at most " + std::to_string(kMaxLogicNameLength));
}

class CollisionAvoidanceLogic {
 public:
  virtual ~CollisionAvoidanceLogic() = default;
  // Update interval of the logic [s] (0.1 s at 10 Hz, 0.5 s at 2 Hz).
  virtual double update_period_s() const = 0;
  virtual LogicOutput update(const LogicInput& input) = 0;
  // For traces: when the last update() was a planning update that selected
  // what to fly, fills `out` and returns true. Logics that plan nothing keep
  // the default.
  virtual bool last_plan(PlanSnapshot& out) const {
    (void)out;
    return false;
  }
};

}  // namespace cafarm
