#pragma once
// Linear closest point of approach and the conflict (alert) test of the thesis
// §3.6.1 (after Carbone et al. 2006). Small pure functions, reused by the
// baseline logic, the deliberative logic's direct collision risk and the
// outcome evaluation.
//
// Conventions (eq. 3.6.3 and the footnote to it):
//   r    = P_B - P_A   position of the intruder B relative to the host A [m] @frame N
//   V_AB = V_A - V_B   velocity of the host relative to the intruder [m/s] @frame N
// so A moves relative to B with V_AB, and the pair converges when r . V_AB > 0.
// Everything is in the navigation frame N (north-east-down); "vertical" is D.
#include <string>
#include <vector>

#include "core/frames.hpp"
#include "core/param_registry.hpp"
#include "core/units.hpp"

namespace cafarm {

// Below this relative speed [m/s] the separation is treated as constant: the
// time to CPA is 0 ("now" is a closest point) and the miss distance is |r|.
inline constexpr double kCpaMinRelativeSpeedMps = 1e-9;

// r = |r| [m] (eq. 3.6.4).
double range_m(const Vec3& r);
// r_dot = -(V_AB . r) / |r| [m/s] (eq. 3.6.4): negative while converging.
// 0 when co-located (|r| = 0).
double range_rate_mps(const Vec3& r, const Vec3& v_ab);
// Linear time to CPA t_c,lin = (r . V_AB) / |V_AB|^2 [s] (eq. 3.6.6):
// > 0 converging, < 0 the CPA is in the past, 0 when |V_AB| ~ 0.
double time_to_cpa_s(const Vec3& r, const Vec3& v_ab);
// Minimum separation vector d_AB = t_c,lin V_AB - r [m] (eq. 3.6.7): the
// position of A relative to B at the linear CPA.
Vec3 miss_vector_m(const Vec3& r, const Vec3& v_ab);
// Linear miss distance d_c,lin = |d_AB| [m] (eq. 3.6.8).
double miss_distance_m(const Vec3& r, const Vec3& v_ab);
// Horizontal (N-E) and vertical (|D|) parts of a relative position [m].
double horizontal_range_m(const Vec3& r);
double vertical_range_m(const Vec3& r);

// Everything the detection and the evaluation ask of one relative state.
struct CpaGeometry {
  double range_m = 0.0;             // |r| [m]
  double range_rate_mps = 0.0;      // r_dot [m/s], < 0 converging
  double time_to_cpa_s = 0.0;       // t_c,lin [s]
  double miss_distance_m = 0.0;     // d_c,lin [m]
  Vec3 miss_vector_m = Vec3::Zero();  // d_AB [m] @frame N
  double horizontal_range_m = 0.0;  // current horizontal range [m]
  double vertical_range_m = 0.0;    // current |p_H,D - p_I,D| [m] (eq. 3.6.11)
  double horizontal_miss_m = 0.0;   // horizontal part of d_AB [m]
  double vertical_miss_m = 0.0;     // vertical part of d_AB [m]
};

CpaGeometry cpa_geometry(const Vec3& r, const Vec3& v_ab);
// From the two aircraft states (host A, intruder B), all @frame N.
CpaGeometry cpa_geometry(const Vec3& host_position_m, const Vec3& host_velocity_mps,
                         const Vec3& intruder_position_m, const Vec3& intruder_velocity_mps);

// Alerting thresholds of eq. 3.6.10 and the trigger zone of eq. 3.6.11.
struct ConflictDetectionParams {
  // t_TH [s]: alert only when the CPA is at most this far ahead (Table 3.8: 15 or 30 s).
  double time_threshold_s = 30.0;
  // R_TH [m]: alert when the linear miss distance is at most this (Table 4.4: 250..6560 ft).
  double distance_threshold_m = 500.0 * units::ft;
  // r_TH [m], trigger-zone range (eq. 3.6.11). Open value: the FOR range limit
  // 5 NM (Table 3.8), so nothing is declared beyond what a sensor could see.
  double trigger_range_m = 5.0 * units::nm;
  // dh_TH [m], trigger-zone altitude difference (eq. 3.6.11). Open value:
  // 3000 ft, permissive so that eq. 3.6.10 alone decides by default; to be
  // calibrated against the alert counts of Table 4.5.
  double trigger_altitude_m = 3000.0 * units::ft;

  // Empty when valid; otherwise one message per offending field, each key
  // preceded by `prefix` (e.g. "detection."), from detection_registry().
  std::vector<std::string> validate(const std::string& prefix = "") const;
};

// The declaration of the four detection parameters (t_TH, R_TH, the trigger zone).
const params::Registry<ConflictDetectionParams>& detection_registry();

// eq. 3.6.10: d_c,lin <= R_TH and 0 < t_c,lin <= t_TH.
bool alert_condition(const CpaGeometry& g, const ConflictDetectionParams& p);
// eq. 3.6.11: r <= r_TH and |p_H,D - p_I,D| <= dh_TH.
bool in_trigger_zone(const CpaGeometry& g, const ConflictDetectionParams& p);
// A conflict is declared when both hold (Table 3.6 "Conflict Detected").
bool conflict_detected(const CpaGeometry& g, const ConflictDetectionParams& p);

}  // namespace cafarm
