#pragma once
// Parameters of the deliberative (trajectory-planning) collision avoidance
// logic of the thesis Chapter 6 (Figure 6.1b): the baseline's conflict
// detection and state machine (§6.1) with the three-layer resolution of §6.2
// (Trajectory Planner, Trajectory Manager, Trajectory Tracker). Values the
// thesis leaves open are named defaults here and rows of
// docs/assumptions/deliberative.md.
//
// Name form (logic_factory.hpp): "CAS-<t s>-<d ft>-TP" with an optional
// "@<planning rate>Hz", e.g. CAS-30-500-TP (= CAS-30-500-TP@2Hz, the thesis's
// "Deliberative (2Hz)"): the CAS-<t>-<d> detection of Table 4.4 and the
// Trajectory-Planning resolution. The rate is the rate of the state machine
// and of the planner; the tracker runs at tracker_rate_hz (10 Hz).
#include <cstdint>
#include <string>
#include <vector>

#include "core/units.hpp"
#include "logic/baseline/baseline_params.hpp"
#include "planner/params.hpp"

namespace cafarm {

// One PID loop of the Trajectory Tracker (Figure 6.8, Table 6.1): output =
// Kp e + Ki integral(e) + Kd e-dot, saturated to [lower, upper].
struct PidGains {
  double kp = 0.0;
  double ki = 0.0;
  double kd = 0.0;
  double upper = 0.0;  // output saturation, in the output's unit
  double lower = 0.0;
};

// Anti-windup of the PID integrators (Figure 6.8 shows "saturation and
// anti-windup" without saying which kind; open value).
enum class AntiWindup : std::uint8_t {
  clamping = 0,         // conditional integration: hold the integral while the output is
                        // saturated and the error would drive it further into saturation
  back_calculation = 1, // the integral (in output units) also integrates K_b (u_sat - u)
};

struct TrackerParams {
  // Update rate of the tracker [Hz] = the logic's update rate (open value:
  // the thesis's tracker runs inside the Simulink loop; 10 Hz is the rate of
  // the reactive logic and of the farm's 0.1 s samples).
  double rate_hz = 10.0;
  // Table 6.1. Along-track error e_x [m] -> horizontal speed V_H,fb [m/s].
  PidGains along{.kp = 2.0, .ki = 1.0, .kd = 8.0, .upper = 15.0, .lower = -15.0};
  // Off-track error e_y [m] -> track correction chi_fb, gains in deg per m
  // (deg/(m s), deg/(m/s)) and limits +-9 deg (Table 6.1 prints [deg]); stored in rad.
  PidGains cross{.kp = 1.0 * units::deg, .ki = 0.025 * units::deg, .kd = 5.0 * units::deg,
                 .upper = 9.0 * units::deg, .lower = -9.0 * units::deg};
  // Vertical-track error e_z [m] (down) -> -V_V,fb [m/s] (the footnote to
  // §6.2.3: e_z is down, V_V up, hence the minus).
  PidGains vertical{.kp = 1.0, .ki = 1.0, .kd = 15.0, .upper = 10.0, .lower = -10.0};
  AntiWindup anti_windup = AntiWindup::clamping;
  double back_calculation_gain = 1.0;  // K_b [1/s], only with back_calculation
  // The host's vertical-speed envelope (Table 3.7 envelope protection,
  // HostParams::protect_vertical_speed_*): the command is limited to it, as
  // the host would limit it anyway (so the thesis's results do not move).
  double vertical_speed_limit_mps = 2000.0 * units::ft_per_min;
  // Improved logic ("envelope"): also hold the vertical integral while the
  // total command sits at that limit and the error pushes further (the
  // thesis's anti-windup sees only the feedback's own saturation).
  bool envelope_aware_integration = false;

  double period_s() const { return 1.0 / rate_hz; }
};

// Plan Selector (§6.2.2, Figure 6.5): metric = sum_k w_k * criterion_k / scale_k
// over the four criteria of the Plan Assessor; the smaller metric wins. The
// thesis gives neither weights nor normalisation (open values).
struct AssessorWeights {
  double direct_collision = 1.0;      // w for the logical direct collision risk (0 or 1)
  double trajectory_collision = 1.0;  // w for the max obstacle violation [%]
  double flyability = 1.0;            // w for the max performance violation [%]
  double deviation = 1.0;             // w for the deviation risk [m]
  double trajectory_collision_scale_pct = 100.0;  // 100 %: the intruder at the volume's centre (E = 0)
  double flyability_scale_pct = 100.0;            // 100 %: a limit exceeded by its own size
  double deviation_scale_m = 500.0 * units::ft;   // the NMAC horizontal radius
  // Violations up to this are counted as zero (the planner's "feasible"
  // tolerance, Table 5.3), so numerical noise between two feasible plans
  // does not decide; ties go to the new resolution trajectory.
  double violation_dead_zone_pct = 1.0;
};

// What the host flies before the first resolution trajectory is usable
// (the update of the alert, §6.2.1 latency). Figure 6.5 (update i-1): the
// memory is initialised "with a straight-line trajectory via projecting the
// navigation state".
enum class InitialPlan : std::uint8_t {
  straight_line = 0,        // the host's current velocity (Figure 6.5)
  baseline_resolution = 1,  // a straight line at the baseline's resolution velocity (§3.6.2)
};

// The ingredients of the improved deliberative logic (issue 9,
// docs/deliberative.md "The improved logic"), each switchable. All off is the
// thesis's logic as printed ("CAS-<t>-<d>-TP"); all on is "CAS-<t>-<d>-TPX".
// Names: "TP+volume+reactive" adds ingredients to the thesis's logic,
// "TPX~reactive" removes one from the improved logic.
struct Improvements {
  // "volume": the protected volume sized for the error budget of §5.2.2
  // (ErrorBudget), growing from the conflict's opening instead of from each re-plan.
  bool error_budget_volume = false;
  // "reactive": the baseline's geometric resolution (§3.6.2) as one more
  // candidate of the Plan Generator, flown as the baseline flies it (at the
  // tracker rate) when the Selector picks it; the improved Selector
  // (select_improved_plan) prefers safe candidates by route deviation.
  bool reactive_candidate = false;
  // "hysteresis": keep the side the selected plan passes the intruder on
  // unless no candidate on that side is safe.
  bool sense_hysteresis = false;
  // "dense": the Plan Assessor checks the volume every 0.1 s (not 0.5 s), so
  // a plan that passes through it between two collocation points is refused.
  bool dense_check = false;
  // "envelope": the tracker's vertical integral respects the host's envelope
  // (TrackerParams::envelope_aware_integration).
  bool host_envelope = false;
  // "fallback": when no candidate is safe, manoeuvre commands judged on the
  // host's predicted response (FallbackParams, fallback.hpp) instead of the
  // smallest thesis metric.
  bool fallback = false;
  // "accel": the intruder's acceleration, estimated from the track's
  // velocities, in the Plan Assessor's and the fallback's predictions (the
  // planner keeps the linear projection of eq. 5.2.10).
  bool intruder_acceleration = false;

  // Not an ingredient of TPX (off in TP and TPX alike, added by name with
  // "+detect10"): the conflict detection and the state machine step at the
  // tracker rate (10 Hz), as the reactive logic at 10 Hz does, instead of at
  // the planning rate; planning stays at the planning rate (a conflict opened
  // between two planning updates starts a planning update there). It changes
  // the alerts (Pr(UA) becomes the 10 Hz reactive logic's), so it is the
  // logic to compare with CAS-30-500 at equal detection.
  bool fast_detection = false;
  // Not an ingredient of TPX either (added with "+blind"): track-loss-aware
  // clearance. While a conflict is open, (1) a track coming out of a
  // Predicted_Track spell counts as beyond the FOR until it has been
  // Updated_Track for ErrorBudget::reacquisition_settle_s (the
  // alpha-beta-gamma filter's output after a prediction spell can be off by
  // tens of m/s); (2) on an extrapolated intruder "Conflict Resolved" needs
  // the thresholds widened by the extrapolation's error
  // (BaselineParams::extrapolation_error_*), and the protected volume and the
  // fallback's cylinder widen by it too. So the host does not return to its
  // route on a guess while it cannot see the intruder.
  bool track_loss_clearance = false;
  // Extras of the planner itself (added with "+pathrate" and "+between"; not
  // ingredients of TPX: measured on their own, docs/deliberative.md).
  // "+pathrate": the planner's NLP bounds the flight-path rate at the host's
  // limit (ResponseModel::flight_path_rate_max_rad_s), so a plan's vertical
  // manoeuvre is one the host can fly (PlannerParams::flight_path_rate_max_rad_s).
  bool planner_flight_path_rate = false;
  // "+between": the planner's obstacle constraint also between collocation
  // points (between_points_substeps instants per interval;
  // PlannerParams::obstacle_substeps), as "dense" does in the Assessor.
  bool planner_between_points = false;

  bool operator==(const Improvements&) const = default;
};

// The error budget of the improved logic's protected volume (§5.2.2 names
// estimation uncertainty, sensor accuracy and imperfect execution), turned
// into the margins of planner::protected_volume_axes at each planning update:
//   horizontal margin = k sigma_p,h;   vertical margin = k sigma_p,v + a_V T^2 / 2;
//   rate margin = k sigma_v (the linear prediction's error per second ahead);
//   growth offset = min(time since the conflict opened, growth_offset_max_s).
// sigma_p, sigma_v: the track's reported 1-sigma errors (Track, surveillance).
struct ErrorBudget {
  double sigma_multiplier = 2.0;             // k (two sigma: ~95 % per axis)
  // Unpredicted intruder vertical acceleration the plan must absorb [m/s^2]
  // (the linear projection of eq. 5.2.10 ignores it; 82.7 % of the standard
  // set's intruders accelerate vertically, Table 4.2).
  double intruder_vertical_accel_mps2 = 1.0;
  // The host's vertical response lag [s]: the time its autopilot needs to
  // change the vertical path (tau_gamma = 2 s plus the 0.582 deg/s
  // flight-path-rate limit, Table 3.7), over which the intruder's
  // acceleration goes uncorrected.
  double host_vertical_lag_s = 4.0;
  double growth_offset_max_s = 30.0;         // cap of the growth offset [s]
  // The same acceleration acting over the prediction itself: the vertical
  // semi-axis grows by a_V min(t, accel_time_max_s)^2 / 2 (0 s: off).
  double accel_time_max_s = 10.0;
  // Intruder acceleration estimate ("accel"): the track velocity's change over
  // this window [s], each component soft-thresholded at k sqrt(2) sigma_v / window
  // (so that noise alone gives zero), applied for at most accel_projection_max_s.
  double accel_window_s = 2.0;
  double accel_projection_max_s = 10.0;
  // "+blind": a re-acquired track counts only after this long in
  // Updated_Track [s] (three tracker updates of 1 s).
  double reacquisition_settle_s = 3.0;
  // A candidate is safe only while the host is this close to it [m] (100 ft).
  double tracking_tolerance_m = 100.0 * units::ft;
};

// The logic's own model of the host's response to a manoeuvre command (the
// §3.4.3 autopilot's desired dynamics and flight-control limits, Table 3.7),
// for the fallback's predictions; the logic does not read the host model.
struct ResponseModel {
  double tau_track_s = 2.0;                                     // tau_heading (eq. 3.4.23)
  double tau_flight_path_s = 2.0;                               // tau_gamma
  double tau_speed_s = 5.0;                                     // tau_airspeed
  double turn_rate_max_rad_s = 9.0 * units::deg;                // |chi-dot| (Table 3.7)
  // A coordinated turn's rate is also bounded by the bank limit, chi-dot <=
  // g tan(mu_max) / V (4.7 deg/s at 120 m/s), and reached no faster than the
  // bank-rate limit allows: |chi-ddot| <= g mu-dot_max / V (Table B.1).
  double bank_max_rad = 45.0 * units::deg;
  double bank_rate_max_rad_s = 15.0 * units::deg;
  double flight_path_rate_max_rad_s = 0.582 * units::deg;       // |gamma-dot| (Table 3.7 note b)
  double speed_rate_max_mps2 = 2.0 * units::ft_per_s2;          // |V-dot| (Table 3.7)
  double vertical_speed_max_mps = 2000.0 * units::ft_per_min;   // envelope protection (Table 3.7)
};

struct FallbackParams {
  ResponseModel response;
  double turn_rad = 90.0 * units::deg;  // the hard turns' track change from the current track
  double horizon_s = 30.0;              // predicted over [now, now + horizon]
  double dt_s = 0.5;                    // prediction and scoring step
  // The held command is kept unless another's normalised miss is larger by this.
  double switch_margin = 0.1;
};

struct DeliberativeParams {
  // Conflict detection and state machine (§6.1: the same as the baseline's,
  // Figure 3.18). baseline.update_rate_hz is the planning rate: the state
  // machine and the planner run together every planning period.
  BaselineParams baseline = [] {
    BaselineParams b;
    b.update_rate_hz = 2.0;  // "Deliberative (2Hz)", Table 6.2
    return b;
  }();
  // Trajectory Planner (§6.2.1, Chapter 5).
  planner::PlannerParams planner;
  // The planner's default solver (docs/planner.md: the fastest, 100 % of the
  // shipped set's non-critical cases); never "ipopt" by default: not safe
  // concurrently.
  std::string solver = "sqp";
  // Planner budget in problem evaluations (deterministic, never wall time);
  // the sqp / slsqp default total (docs/planner.md).
  int planner_max_evaluations = 600;
  // The planner answers one planning period later (§6.2.1 response time 0.5 s):
  // it plans from the state projected one planning period ahead.
  // Samples of a planned trajectory kept for the tracker [s].
  double trajectory_sample_s = 0.1;
  // Bring the projected host velocity inside the planner's speed and
  // vertical-speed limits before planning (as §5.5.1 removes the initial
  // infeasibility of its test cases): an encounter host faster than
  // planner.speed_max_mps (119 m/s "for CR", Table B.1) would otherwise make
  // every plan infeasible from its first point. The tracker absorbs the
  // difference. Open value.
  bool condition_projected_state = true;
  TrackerParams tracker;
  AssessorWeights weights;
  InitialPlan initial_plan = InitialPlan::straight_line;
  // The improved logic's ingredients (all off: the thesis's logic) and its error budget.
  Improvements improvements;
  // "+between": obstacle rows per interval of the planner's collocation
  // points (1 s apart: every 0.2 s, as fine as a 300 m/s closure needs to
  // cross no 60 m of the volume unseen). Open value.
  int between_points_substeps = 4;
  ErrorBudget error_budget;
  FallbackParams fallback;

  double planning_period_s() const { return baseline.update_period_s(); }
  // Tracker updates per planning update (planning period / tracker period).
  int tracker_steps_per_plan() const;

  // Empty when valid; otherwise one readable message per offending field.
  std::vector<std::string> validate() const;

  // Parses "CAS-<t s>-<d ft>-TP" or "CAS-<t s>-<d ft>-TP@<rate>Hz" (numbers:
  // digits with an optional decimal part, > 0), the improved "-TPX" and the
  // ingredient forms "-TP+<ingredient>..." / "-TPX~<ingredient>..."
  // (ingredient_names()), and the extras "+detect10"
  // (Improvements::fast_detection) and "+blind" (track_loss_clearance) on
  // either, and the planner extras "+pathrate" and "+between"; other fields from `base`.
  // Throws std::invalid_argument naming the form for a malformed name and
  // the field with its range for a value out of range.
  static DeliberativeParams from_name(const std::string& name);
  static DeliberativeParams from_name(const std::string& name, const DeliberativeParams& base);
  // Canonical name, e.g. "CAS-30-500-TP", "CAS-30-500-TPX~reactive" (rate
  // suffix only when not 2 Hz; the shorter of the + and ~ forms).
  std::string name() const;
  // The improved logic: every ingredient on.
  static Improvements all_improvements();
  // Ingredient names in name order: volume, reactive, hysteresis, dense, envelope, fallback, accel.
  static const std::vector<std::string>& ingredient_names();
  // The extras, added with + to -TP or -TPX: detect10, blind, pathrate, between.
  static const std::vector<std::string>& extra_names();
};

// The declaration of every deliberative parameter: the baseline's (detection,
// state machine; update_rate_hz is the planning rate), `planner.*`, `tracker.*`,
// `weights.*`, `improvements.*`, `error_budget.*`, `fallback.*`: the keys of a
// `kind = "deliberative"` logic table (docs/parameters.md).
// tracker.envelope_aware_integration is not a key: improvements.envelope sets it.
const params::Registry<DeliberativeParams>& deliberative_registry();

// True when `name` starts like a deliberative name ("CAS-" and "-TP"),
// whether or not it is well formed.
bool looks_like_deliberative_name(const std::string& name);

}  // namespace cafarm
