#pragma once
// Parameters of the trajectory planning algorithm (TPA), thesis Chapter 5,
// Appendix B Table B.1 (Jetstream 31 limits) and Appendix C Table C.1.
// SI inside; every default names its source; values the thesis leaves open are
// listed in docs/assumptions/planner.md.
// The aircraft numbers are the planner's own copy (the planning model is a
// reduced-order model, eq. 5.2.3-5.2.4); they do not depend on common/host/.
#include <array>
#include <string>
#include <vector>

#include "core/param_registry.hpp"
#include "core/units.hpp"

namespace cafarm::planner {

inline constexpr int kNumVariables = 15;          // eq. 5.3.19
inline constexpr int kConstraintsPerPoint = 17;   // eq. 5.2.12-5.2.13
inline constexpr int kNumCostTerms = 8;           // Figure 5.7: eight cost components

// Index of each of the 17 constraints at one collocation point (eq. 5.2.13 order).
enum ConstraintIndex : int {
  kThrottleMax = 0, kThrottleMin, kBankMax, kBankMin, kLoadMax, kLoadMin,   // psi_c
  kDownMax, kDownMin, kSpeedMax, kSpeedMin,                                 // psi_s
  kDownRateMax, kDownRateMin, kSpeedRateMax, kSpeedRateMin, kBankRateMax, kBankRateMin,  // psi_d
  kObstacle                                                                 // psi_o (eq. 5.2.8)
};

// Index of the eight cost components (eq. 5.2.21-5.2.31, 5.2.20 as in the
// footnote to Figure 5.7: track and flight-path deviation and final acceleration).
enum CostIndex : int {
  kCostRoute = 0, kCostConverging, kCostInvisibility, kCostTrack, kCostFlightPath,
  kCostAccelNorth, kCostAccelEast, kCostAccelDown
};

struct PlannerParams {
  // --- transcription (§5.2.3, §5.3.4; open values, thesis-map §4) ---
  double horizon_s = 30.0;        // t_f [s]: "short duration (about 30 seconds)" (§5.2.1)
  int collocation_points = 31;    // N, uniform (eq. 5.3.22): one point per second

  // --- planning aircraft model: Jetstream 31 (Table B.1, ../shared/reference/js31.md) ---
  double mass_kg = 6200.0;                 // m, BADA reference mass
  double wing_area_m2 = 25.2;              // S
  double cd0 = 0.017637;                   // C_D0 (BADA JS32 cruise)
  double k_induced = 0.056015;             // k = C_D2 (BADA JS32 cruise)
  double ctc1_W = 924971.0;                // C_Tc1 in SI (1 798 000 kt N), turboprop
  double ctc2_m = 20983.0;                 // C_Tc2 in SI (68 842 ft)
  double ctc3_N = 0.0;                     // C_Tc3
  double ctcr = 0.95;                      // C_Tcr, max cruise thrust factor (BADA global)
  double cl0 = 0.30;                       // C_L0 (js31.md estimate)
  double cl_alpha_per_rad = 5.0;           // C_L_alpha [1/rad] (js31.md estimate)
  double alpha_max_rad = 15.0 * units::deg;  // alpha_max (Table B.1), gives n_z,max (Remark 5.1)
  double alpha_min_rad = -3.0 * units::deg;  // alpha_min (Table B.1), gives n_z,min (open)
  double load_factor_structural = 2.5;     // n_max^str (Table B.1)

  // Limits of eq. 5.2.5-5.2.7 (Table B.1 "for CR" values where given).
  double throttle_min = 0.0;                       // T-bar_min (eq. 3.4.6)
  double throttle_max = 1.0;                       // T-bar_max (eq. 3.4.6)
  double bank_max_rad = 45.0 * units::deg;         // mu_max = -mu_min
  double bank_rate_max_rad_s = 15.0 * units::deg;  // mu-dot_max = -mu-dot_min
  double speed_min_mps = 77.0;                     // V_a,min^CR
  double speed_max_mps = 119.0;                    // V_a,max^CR
  double vertical_speed_max_mps = 1968.0 * units::ft_per_min;  // V_V,max^CR = -V_V,min^CR
  double speed_rate_max_mps2 = 2.0 * units::ft_per_s2;  // V-dot_max = -V-dot_min (Table 3.7; open)
  double altitude_min_m = 0.0;                     // p3 limits from the envelope (eq. 3.4.7; open)
  double altitude_max_m = 25000.0 * units::ft;     // h_max (Table B.1)

  // --- protected volume (eq. 5.2.9-5.2.11, Table C.1) ---
  double separation_horizontal_m = 500.0 * units::ft;  // R
  double separation_vertical_m = 100.0 * units::ft;    // H
  double volume_scale = 1.0;                           // lambda
  double growth_factor = 2.0;                          // g
  double growth_time_constant_s = 30.0;                // tau
  // Error-budget terms of the improved deliberative logic (CAS-<t>-<d>-TPX,
  // docs/deliberative.md); all zero in the thesis's volume (then the axes are
  // eq. 5.2.9-5.2.11 exactly, bit for bit). See protected_volume_axes().
  double volume_margin_horizontal_m = 0.0;  // added to R (estimation and execution error)
  double volume_margin_vertical_m = 0.0;    // added to H
  double volume_margin_rate_mps = 0.0;      // added to R and H per second of prediction (velocity error)
  double volume_growth_offset_s = 0.0;      // time already elapsed in the conflict: growth g^((t + offset)/tau)
  double volume_margin_vertical_accel_mps2 = 0.0;  // a_V: H grows by a_V min(t, t_a)^2 / 2 (unpredicted climb or descent)
  double volume_margin_accel_time_max_s = 0.0;     // t_a: the prediction time over which a_V acts at most

  // --- extra rows of the improved logic's extras (docs/deliberative.md "+pathrate",
  // "+between"); 0 = off, and then the NLP is Problem 5.3.1 exactly (17 N + 1 rows) ---
  // |gamma-dot| <= this at every collocation point after the first [rad/s]: the
  // host's flight-path-rate limit (0.582 deg/s, Table 3.7 note b), which the
  // planning model of eq. 5.2.3 does not have (it bounds n_z only).
  double flight_path_rate_max_rad_s = 0.0;
  // The obstacle row (eq. 5.2.8) also at this many equally spaced instants
  // between two collocation points, so no plan passes through the volume
  // between two of them.
  int obstacle_substeps = 0;

  // --- field of regard for L3 (eq. 5.2.28; Table 3.8) ---
  double for_range_m = 5.0 * units::nm;
  double for_azimuth_rad = 110.0 * units::deg;
  double for_elevation_rad = 15.0 * units::deg;

  // --- reduced solution space (eq. 5.4.3-5.4.9, Table C.1) ---
  double final_azimuth_max_rad = 45.0 * units::deg;   // Phi_pf,max = -Phi_pf,min
  double jerk_max_mps3 = 50.0;                        // jerk bound (Table C.1 prints m^4/s)
  double track_change_max_rad = 90.0 * units::deg;    // Delta chi
  double final_accel_long_max_mps2 = 3.0;             // a_max^long (open)
  double final_accel_norm_max_mps2 = 1.5;             // a_max^norm (open)

  // --- cost scaling (eq. 5.4.14-5.4.15; open values): F-bar = sum w_i |F_i| / scale_i ---
  std::array<double, kNumCostTerms> cost_weights = {1, 1, 1, 1, 1, 1, 1, 1};
  // Scales: route (2 a0)^2 t_f ~ 5.6e6 m^2 s; converging 1000 m; invisibility t_f;
  // track 30 deg; flight path 5 deg; final accelerations 1 m/s^2.
  std::array<double, kNumCostTerms> cost_scales = {5.6e6, 1000.0, 30.0, 30.0 * units::deg,
                                                   5.0 * units::deg, 1.0, 1.0, 1.0};
  double smooth_abs_eps = 1e-3;   // |x| ~ sqrt(x^2 + eps^2) - eps so gradients exist (open)

  // --- stage-2 penalty (eq. 5.4.21; open) ---
  double penalty_rho = 10.0;      // rho
  double penalty_kappa = 10.0;    // kappa

  // --- result classes (Table 5.3), violations in percent (Remark 5.4) ---
  double feasible_tolerance_pct = 1.0;
  double acceptable_tolerance_pct = 10.0;

  // Readable errors naming the field and the allowed range; empty when valid:
  // the registry's ranges, then relation_errors().
  std::vector<std::string> validate() const;
  // The relations between fields that per-field ranges cannot say (min <= max, ...).
  std::vector<std::string> relation_errors() const;
};

// Semi-axes of the protected volume around the linearly projected intruder
// t_s seconds after the planning instant (eq. 5.2.9-5.2.11):
//   a(t) = lambda sqrt(2) (R + m_h + m_r t) g^((t + t_0)/tau),
//   b(t) = lambda sqrt(2) (H + m_v + m_r t + a_V min(t, t_a)^2 / 2) g^((t + t_0)/tau),
// with the margins m and the offset t_0 of the error budget (zero in the thesis).
struct VolumeAxes {
  double horizontal_m = 0.0;  // a
  double vertical_m = 0.0;    // b
};
VolumeAxes protected_volume_axes(const PlannerParams& p, double t_s);

// Hooke-Jeeves parameters (Algorithms C.1/C.2, Table C.1).
struct HookeJeevesParams {
  double step_base = 1.3;     // h_i = step_base^-i
  int step_count = 21;        // i = 0..20
  // Direction matrix V = diag(...) in the scaled variables (§C.2).
  std::array<double, kNumVariables> directions = {0.01,  0.1,   0.1,   0.1,  0.001,
                                                  0.001, 0.001, 0.001, 0.001, 0.001,
                                                  0.01,  0.01,  0.01,  0.001, 0.001};
  double objective_tolerance = 1e-8;   // epsilon_f
  double objective_target = 1.0;       // f_tar
  // Evaluation budgets: Table C.1 gives 3000; §5.5 used 4500 in all (stage 1 used
  // 25% of its limit, stage 2 97% of its limit on 1462 evaluations -> 3000 + 1500).
  int stage1_max_evaluations = 3000;
  int stage2_max_evaluations = 1500;

  std::vector<std::string> validate() const;
};

// The declarations of every planner and Hooke-Jeeves parameter (the
// `planner.*` keys of a deliberative logic table; docs/parameters.md).
const params::Registry<PlannerParams>& planner_registry();
const params::Registry<HookeJeevesParams>& hooke_jeeves_registry();
// Names of the cost components in CostIndex order ("route", ..., "accel_down").
const std::vector<std::string>& cost_term_names();

}  // namespace cafarm::planner
