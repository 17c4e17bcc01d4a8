#pragma once
// Surveillance and tracking model (thesis §3.5, Figures 3.14 and 3.17,
// Tables 3.4, 3.5 and 3.8).
//
// In:  HostNavigation (attitude and position of the host, for the field-of-
//      regard geometry), IntruderTruth x_I (eq. 3.3.5), both @frame N;
//      a RandomStream for the measurement error (eq. 3.5.13); time and step.
// Out: Track: status (Figure 3.17), delta_FOR of the current step
//      (eq. 3.5.12, for lambda_ava of eq. 4.3.1) and the estimate of the
//      intruder's absolute position and velocity @frame N.
//      With status == no_track the position and velocity are zero and carry
//      no information: the logic must not use them.
// State: SurveillanceModel::State (track status, measurement window, the
//      last valid measurement, the alpha-beta-gamma filter).
//
// The four conditions of Figure 3.14 come from two switches:
//   ideal        FOR off, noise off: the true intruder state, status
//                updated_track at every step; no state machine, no filter.
//   noisy        FOR off, noise on: every measurement valid; state machine
//                and alpha-beta-gamma filter on x_I + kappa UL xi.
//   limited FOR  FOR on, noise off: state machine on the FOR-gated
//                measurements, no filter: the output is the latest valid
//                (true) measurement, propagated at constant velocity when
//                the intruder is outside the FOR (exact truth inside it).
//   realistic    FOR on, noise on: state machine and filter on the
//                FOR-gated noisy measurements.
// Every choice the thesis leaves open: docs/assumptions/surveillance.md.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/frames.hpp"
#include "core/param_registry.hpp"
#include "core/signals.hpp"
#include "core/units.hpp"

namespace cafarm {

class RandomStream;

using Vec6 = Eigen::Matrix<double, 6, 1>;

// Frame the field of view is fixed to (§3.5.2, Figure 3.16).
enum class ForFrame : std::uint8_t {
  body_fixed = 0,       // C_BN(phi, theta, psi): the FOV rolls with the wings
  roll_stabilised = 1,  // C_BN(0, theta, psi): the FOV is stabilised in roll only
};

// When the alpha-beta-gamma filter (eq. 3.5.17-3.5.18) runs.
enum class FilterRate : std::uint8_t {
  every_measurement = 0,     // at each step (sensor = simulation rate), Delta t = dt
  every_tracker_update = 1,  // at each tracker update, Delta t = tracker interval;
                             // the output is the filter's prediction (eq. 3.5.17) in between
};

// Spherical coordinates of a relative position (eq. 3.5.10-3.5.11).
struct SphericalCoordinates {
  double range_m = 0.0;        // r = |p|
  double azimuth_rad = 0.0;    // Phi = atan2(y, x) in (-pi, pi], positive to the right
  double elevation_rad = 0.0;  // Theta = -asin(z / r) in [-pi/2, pi/2], positive up; 0 at r = 0
};

// T_r^s of eq. 3.5.11 (atan2 instead of arctan(y/x), so that azimuths beyond
// +-90 deg, needed by the +-110 deg limit, are resolved).
SphericalCoordinates to_spherical(const Vec3& p_m);

struct SurveillanceParams {
  // --- Simulation switches (Table 3.8, Table 4.3) ---
  bool field_of_regard_enabled = false;  // FOR switch
  bool noise_enabled = false;            // tracker error (uncertainty) switch
  double noise_level = 1.0;              // kappa_tra [-], tracker error level k of Table 4.3 (kappa = k)

  // --- FOR limits (Table 3.4, eq. 3.5.12), inclusive ---
  double for_range_m = 5.0 * units::nm;           // r_max
  double for_azimuth_rad = 110.0 * units::deg;    // Phi_lim: |Phi| <= Phi_lim
  double for_elevation_rad = 15.0 * units::deg;   // Theta_lim: |Theta| <= Theta_lim
  ForFrame for_frame = ForFrame::body_fixed;

  // --- Measurement error standard deviations, per NED axis (Table 3.5) ---
  double sigma_north_m = 50.0 * units::ft;
  double sigma_east_m = 50.0 * units::ft;
  double sigma_down_m = 50.0 * units::ft;
  double sigma_north_mps = 10.0 * units::ft_per_s;
  double sigma_east_mps = 10.0 * units::ft_per_s;
  double sigma_down_mps = 10.0 * units::ft_per_s;

  // --- Uncertainty level UL per track status (eq. 3.5.13; UL in {0, 1, 1.5, 2}).
  // No_Track has UL 0 and no output. The mapping is not printed in the thesis.
  double ul_new_track = 1.5;
  double ul_updated_track = 1.0;
  double ul_predicted_track = 2.0;

  // --- Track maintenance (§3.5.3, Figure 3.17) ---
  double tracker_update_interval_s = 1.0;   // status updates every interval (footnote: 1-5 s)
  double valid_measurement_fraction = 0.8;  // ValidMeasurement: >= 80% of the window's samples valid
  double max_predicted_time_s = 5.0;        // Predicted for this long -> No_Track (drop rule)

  // --- Alpha-beta-gamma filter (eq. 3.5.15-3.5.19), the same gains on all six components ---
  double alpha = 0.4;
  double beta = 0.1;
  double gamma = 0.01;
  FilterRate filter_rate = FilterRate::every_measurement;

  // Empty when valid; otherwise one readable message per offending field.
  std::vector<std::string> validate() const;

  // The four conditions of Figure 3.14 (Table 4.3: cooperative-0, cooperative-k,
  // non-cooperative-0, non-cooperative-k).
  static SurveillanceParams ideal();
  static SurveillanceParams noisy(double kappa);
  static SurveillanceParams limited_for();
  static SurveillanceParams realistic(double kappa);

  bool operator==(const SurveillanceParams&) const = default;
};

// The declaration of the surveillance model's parameters beside the condition's
// switches (field_of_regard, noise, noise_level, roll_stabilised_for are the
// condition's own keys): the `surveillance.*` keys of a [[conditions]] table.
const params::Registry<SurveillanceParams>& surveillance_registry();

// The measurement error kappa * UL * xi of eq. 3.5.13 for unit normals xi
// (N, E, D position [m], then N, E, D velocity [m/s]).
Vec6 scaled_measurement_error(const SurveillanceParams& params, double uncertainty_level, const Vec6& unit_normals);

// Steady-state ratio of the alpha-beta-gamma filter's output error to its
// white measurement error (standard deviations), from the error recursion
// e+ = (I - K H) F e + K v with F the constant-acceleration transition and
// K = [alpha, beta / dt, gamma / dt^2] (independent of dt). 1 for alpha = 1.
double filter_noise_ratio(double alpha, double beta, double gamma);

class SurveillanceModel {
 public:
  // Throws std::invalid_argument listing validate()'s messages.
  explicit SurveillanceModel(SurveillanceParams params);

  const SurveillanceParams& params() const { return params_; }

  struct State {
    TrackStatus status = TrackStatus::no_track;
    bool started = false;                // the first step has run (it is also the first tracker update)
    double next_update_time_s = 0.0;     // next tracker update instant
    double window_total_s = 0.0;         // sample time accumulated since the last tracker update
    double window_valid_s = 0.0;         // ... of which inside the FOR
    double predicted_since_s = 0.0;      // when the status last became predicted_track
    SphericalCoordinates measurement;    // spherical coordinates of the current step (FOR on)
    // Latest valid measurement (true intruder state at that time).
    bool has_valid = false;
    double valid_time_s = 0.0;
    Vec3 valid_position_m = Vec3::Zero();
    Vec3 valid_velocity_mps = Vec3::Zero();
    // Alpha-beta-gamma filter: z^est and its first and second derivatives
    // (components N, E, D position, N, E, D velocity), valid at filter_time_s.
    bool filter_initialised = false;
    double filter_time_s = 0.0;
    Vec6 z = Vec6::Zero();
    Vec6 z_rate = Vec6::Zero();
    Vec6 z_accel = Vec6::Zero();
  };

  State initial_state() const { return State{}; }

  // One step at time_s, covering the sample interval dt_s (> 0): gate the
  // measurement, update the status at tracker update instants, add noise,
  // filter. Call with increasing time_s; the first call is a tracker update
  // whose window holds that single sample. When noise is enabled six normals
  // are drawn from `noise` at every step, used or not, so the error sequence
  // depends only on the step index (common random numbers across kappa and FOR).
  Track step(State& state, const HostNavigation& host, const IntruderTruth& intruder, RandomStream& noise,
             double time_s, double dt_s) const;

  // p_I/B of eq. 3.5.9 in the FOR frame (body-fixed or roll-stabilised).
  Vec3 sensor_frame_position(const HostNavigation& host, const Vec3& intruder_position_m) const;
  // delta_FOR of eq. 3.5.12 (limits inclusive).
  bool in_field_of_regard(const SphericalCoordinates& s) const;
  double uncertainty_level(TrackStatus status) const;

 private:
  void transition(State& state, bool valid_measurement, double time_s) const;
  Track estimate(State& state, const IntruderTruth& intruder, bool valid, bool tracker_update,
                 const Vec6& unit_normals, double time_s) const;

  SurveillanceParams params_;
  double filter_noise_ratio_ = 1.0;  // filter_noise_ratio(alpha, beta, gamma)
};

}  // namespace cafarm
