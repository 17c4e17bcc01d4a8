#include "surveillance/surveillance.hpp"
#include "core/validation.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/random.hpp"

namespace cafarm {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Tolerance on "time_s has reached the next tracker update instant": step
// times like 0.1 k carry rounding error, far below any sensible step.
constexpr double kTimeTolerance_s = 1e-6;

void check(std::vector<std::string>& errors, bool ok, const char* field, const char* allowed, double value) {
  if (ok) return;
  std::ostringstream m;
  m << "surveillance." << field << " = " << value << ": allowed " << allowed;
  errors.push_back(m.str());
}

}  // namespace

SphericalCoordinates to_spherical(const Vec3& p_m) {
  SphericalCoordinates s;
  s.range_m = p_m.norm();
  s.azimuth_rad = std::atan2(p_m.y(), p_m.x());
  // Clamp against |z| / r > 1 by rounding.
  s.elevation_rad = s.range_m > 0.0 ? -std::asin(std::fmax(-1.0, std::fmin(1.0, p_m.z() / s.range_m))) : 0.0;
  return s;
}

std::vector<std::string> SurveillanceParams::validate() const {
  std::vector<std::string> e;
  check(e, std::isfinite(noise_level) && noise_level >= 0.0, "noise_level", ">= 0 (kappa)", noise_level);
  check(e, std::isfinite(for_range_m) && for_range_m > 0.0, "for_range_m", "> 0", for_range_m);
  check(e, for_azimuth_rad > 0.0 && for_azimuth_rad <= kPi, "for_azimuth_rad", "in (0, pi]", for_azimuth_rad);
  check(e, for_elevation_rad > 0.0 && for_elevation_rad <= kPi / 2.0, "for_elevation_rad", "in (0, pi/2]",
        for_elevation_rad);
  check(e, for_frame == ForFrame::body_fixed || for_frame == ForFrame::roll_stabilised, "for_frame",
        "body_fixed (0) or roll_stabilised (1)", static_cast<double>(for_frame));
  const double sigmas[6] = {sigma_north_m, sigma_east_m, sigma_down_m, sigma_north_mps, sigma_east_mps, sigma_down_mps};
  const char* sigma_names[6] = {"sigma_north_m",   "sigma_east_m",   "sigma_down_m",
                                "sigma_north_mps", "sigma_east_mps", "sigma_down_mps"};
  for (int i = 0; i < 6; ++i) check(e, std::isfinite(sigmas[i]) && sigmas[i] >= 0.0, sigma_names[i], ">= 0", sigmas[i]);
  check(e, std::isfinite(ul_new_track) && ul_new_track >= 0.0, "ul_new_track", ">= 0", ul_new_track);
  check(e, std::isfinite(ul_updated_track) && ul_updated_track >= 0.0, "ul_updated_track", ">= 0", ul_updated_track);
  check(e, std::isfinite(ul_predicted_track) && ul_predicted_track >= 0.0, "ul_predicted_track", ">= 0",
        ul_predicted_track);
  check(e, std::isfinite(tracker_update_interval_s) && tracker_update_interval_s > 0.0, "tracker_update_interval_s",
        "> 0", tracker_update_interval_s);
  check(e, valid_measurement_fraction > 0.0 && valid_measurement_fraction <= 1.0, "valid_measurement_fraction",
        "in (0, 1]", valid_measurement_fraction);
  check(e, std::isfinite(max_predicted_time_s) && max_predicted_time_s >= 0.0, "max_predicted_time_s", ">= 0",
        max_predicted_time_s);
  // Stability region of the steady-state alpha-beta-gamma filter:
  // 0 < alpha < 2, 0 < beta < 4 - 2 alpha, 0 < gamma < 4 alpha beta / (2 - alpha);
  // here alpha <= 1 (no over-correction) and beta = gamma = 0 is allowed (no filtering).
  check(e, alpha > 0.0 && alpha <= 1.0, "alpha", "in (0, 1]", alpha);
  check(e, beta >= 0.0 && beta < 4.0 - 2.0 * alpha, "beta", "in [0, 4 - 2 alpha)", beta);
  check(e, gamma == 0.0 || (gamma > 0.0 && gamma < 4.0 * alpha * beta / (2.0 - alpha)), "gamma",
        "0 or in (0, 4 alpha beta / (2 - alpha))", gamma);
  check(e, filter_rate == FilterRate::every_measurement || filter_rate == FilterRate::every_tracker_update,
        "filter_rate", "every_measurement (0) or every_tracker_update (1)", static_cast<double>(filter_rate));
  return e;
}

namespace {
// The two switches of Table 4.3 and the noise level; everything else default.
SurveillanceParams with_switches(bool field_of_regard, bool noise, double kappa) {
  SurveillanceParams p;
  p.field_of_regard_enabled = field_of_regard;
  p.noise_enabled = noise;
  p.noise_level = kappa;
  return p;
}
}  // namespace

SurveillanceParams SurveillanceParams::ideal() { return with_switches(false, false, 0.0); }
SurveillanceParams SurveillanceParams::noisy(double kappa) { return with_switches(false, true, kappa); }
SurveillanceParams SurveillanceParams::limited_for() { return with_switches(true, false, 0.0); }
SurveillanceParams SurveillanceParams::realistic(double kappa) { return with_switches(true, true, kappa); }

Vec6 scaled_measurement_error(const SurveillanceParams& p, double uncertainty_level, const Vec6& unit_normals) {
  Vec6 sigma;
  sigma << p.sigma_north_m, p.sigma_east_m, p.sigma_down_m, p.sigma_north_mps, p.sigma_east_mps, p.sigma_down_mps;
  return (p.noise_level * uncertainty_level) * sigma.cwiseProduct(unit_normals);
}

double filter_noise_ratio(double alpha, double beta, double gamma) {
  // dt = 1 without loss of generality: the position error variance does not depend on it.
  Eigen::Matrix3d f;
  f << 1.0, 1.0, 0.5, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0;
  const Eigen::Vector3d k(alpha, beta, gamma);
  const Eigen::RowVector3d h(1.0, 0.0, 0.0);
  const Eigen::Matrix3d a = (Eigen::Matrix3d::Identity() - k * h) * f;
  Eigen::Matrix3d p = k * k.transpose();  // unit measurement variance
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Matrix3d next = a * p * a.transpose() + k * k.transpose();
    const bool settled = (next - p).cwiseAbs().maxCoeff() < 1e-14;
    p = next;
    if (settled) break;
  }
  return std::sqrt(p(0, 0));
}

SurveillanceModel::SurveillanceModel(SurveillanceParams params) : params_(params) {
  require_valid(params_.validate(), "surveillance parameters");
  filter_noise_ratio_ = filter_noise_ratio(params_.alpha, params_.beta, params_.gamma);
}

Vec3 SurveillanceModel::sensor_frame_position(const HostNavigation& host, const Vec3& intruder_position_m) const {
  // eq. 3.5.9: p_I/B = C_HB (p_I - p_H), with C_HB = C_NB since C_NH = I (eq. 3.5.5).
  const double roll = params_.for_frame == ForFrame::body_fixed ? host.roll_rad : 0.0;
  return dcm_nav_to_body(roll, host.pitch_rad, host.yaw_rad) * (intruder_position_m - host.position_m);
}

bool SurveillanceModel::in_field_of_regard(const SphericalCoordinates& s) const {
  return s.range_m <= params_.for_range_m && std::fabs(s.azimuth_rad) <= params_.for_azimuth_rad &&
         std::fabs(s.elevation_rad) <= params_.for_elevation_rad;
}

double SurveillanceModel::uncertainty_level(TrackStatus status) const {
  switch (status) {
    case TrackStatus::new_track: return params_.ul_new_track;
    case TrackStatus::updated_track: return params_.ul_updated_track;
    case TrackStatus::predicted_track: return params_.ul_predicted_track;
    case TrackStatus::no_track: break;
  }
  return 0.0;
}

// Figure 3.17, evaluated at each tracker update instant.
void SurveillanceModel::transition(State& s, bool valid_measurement, double time_s) const {
  switch (s.status) {
    case TrackStatus::no_track:
      if (valid_measurement) s.status = TrackStatus::new_track;
      break;
    case TrackStatus::new_track:
      // A tentative track not confirmed by the next interval is dropped.
      s.status = valid_measurement ? TrackStatus::updated_track : TrackStatus::no_track;
      break;
    case TrackStatus::updated_track:
      if (!valid_measurement) {
        s.status = TrackStatus::predicted_track;
        s.predicted_since_s = time_s;
      }
      break;
    case TrackStatus::predicted_track:
      if (valid_measurement) {
        s.status = TrackStatus::updated_track;
      } else if (time_s - s.predicted_since_s >= params_.max_predicted_time_s - kTimeTolerance_s) {
        s.status = TrackStatus::no_track;
      }
      break;
  }
  if (s.status == TrackStatus::no_track) s.filter_initialised = false;
}

Track SurveillanceModel::step(State& s, const HostNavigation& host, const IntruderTruth& intruder, RandomStream& noise,
                              double time_s, double dt_s) const {
  const auto& p = params_;
  if (!p.field_of_regard_enabled && !p.noise_enabled) {
    // Ideal condition: the true intruder state (§3.5, condition 1).
    s.status = TrackStatus::updated_track;
    s.started = true;
    return Track{TrackStatus::updated_track, true, intruder.position_m, intruder.velocity_mps};
  }

  // 1-2. Relative geometry and FOR gating (eq. 3.5.9-3.5.12); without the FOR
  // every measurement is valid.
  bool valid = true;
  if (p.field_of_regard_enabled) {
    s.measurement = to_spherical(sensor_frame_position(host, intruder.position_m));
    valid = in_field_of_regard(s.measurement);
  }
  Vec6 xi = Vec6::Zero();
  if (p.noise_enabled) {
    for (int i = 0; i < 6; ++i) xi[i] = noise.normal();
  }

  // 3. Track maintenance: the window of samples since the last tracker update.
  s.window_total_s += dt_s;
  if (valid) {
    s.window_valid_s += dt_s;
    s.has_valid = true;
    s.valid_time_s = time_s;
    s.valid_position_m = intruder.position_m;
    s.valid_velocity_mps = intruder.velocity_mps;
  }
  const bool tracker_update = !s.started || time_s >= s.next_update_time_s - kTimeTolerance_s;
  if (tracker_update) {
    // ValidMeasurement: at least the fraction (80%) of the window valid (§3.5.3);
    // the relative slack absorbs rounding of sums of dt.
    const bool valid_measurement =
        s.window_total_s > 0.0 && s.window_valid_s >= p.valid_measurement_fraction * s.window_total_s * (1.0 - 1e-9);
    transition(s, valid_measurement, time_s);
    s.window_total_s = 0.0;
    s.window_valid_s = 0.0;
    if (!s.started) {
      s.started = true;
      s.next_update_time_s = time_s;
    }
    while (s.next_update_time_s <= time_s + kTimeTolerance_s) s.next_update_time_s += p.tracker_update_interval_s;
  }
  return estimate(s, intruder, valid, tracker_update, xi, time_s);
}

Track SurveillanceModel::estimate(State& s, const IntruderTruth& intruder, bool valid, bool tracker_update,
                                  const Vec6& xi, double time_s) const {
  const auto& p = params_;
  Track out;
  out.status = s.status;
  out.in_field_of_regard = valid;
  if (s.status == TrackStatus::no_track) return out;  // no output (UL = 0)

  if (!p.noise_enabled) {
    // Limited-FOR condition: the FOR-restricted true state, no filter. Outside
    // the FOR the latest valid measurement is propagated at constant velocity
    // (inside it the age is zero and the output is the truth, bit for bit).
    const double age_s = time_s - s.valid_time_s;
    out.position_m = s.valid_position_m + s.valid_velocity_mps * age_s;
    out.velocity_mps = s.valid_velocity_mps;
    return out;
  }

  // 4. Measurement error (eq. 3.5.13) at the UL of the current status.
  const Vec6 error = scaled_measurement_error(p, uncertainty_level(s.status), xi);
  auto noisy_measurement = [&](const Vec3& pos, const Vec3& vel) {
    Vec6 m;
    m << pos, vel;
    return Vec6(m + error);
  };

  // 5. Alpha-beta-gamma filter (eq. 3.5.15-3.5.18).
  if (!s.filter_initialised) {
    // eq. 3.5.15: on the first valid measurement. The status can become
    // new_track at an update whose own sample is invalid (>= 80% of the window
    // valid); then the latest valid sample, propagated at constant velocity, is used.
    const Vec3 pos = valid ? intruder.position_m
                           : Vec3(s.valid_position_m + s.valid_velocity_mps * (time_s - s.valid_time_s));
    const Vec3 vel = valid ? intruder.velocity_mps : s.valid_velocity_mps;
    s.z = noisy_measurement(pos, vel);
    s.z_rate.setZero();
    s.z_accel.setZero();
    s.filter_time_s = time_s;
    s.filter_initialised = true;
  } else if (p.filter_rate == FilterRate::every_measurement || tracker_update) {
    const double dt = time_s - s.filter_time_s;
    if (dt > 0.0) {
      // Prediction (eq. 3.5.17).
      s.z += s.z_rate * dt + (0.5 * dt * dt) * s.z_accel;
      s.z_rate += s.z_accel * dt;
      // Correction (eq. 3.5.18) only with a valid measurement; otherwise coast.
      if (valid) {
        const Vec6 residual = noisy_measurement(intruder.position_m, intruder.velocity_mps) - s.z;
        s.z += p.alpha * residual;
        s.z_rate += (p.beta / dt) * residual;
        s.z_accel += (p.gamma / (dt * dt)) * residual;
      }
      s.filter_time_s = time_s;
    }
  }

  // Output z^est (eq. 3.5.16), predicted to time_s when the filter ran earlier.
  const double tau = time_s - s.filter_time_s;
  const Vec6 z = tau > 0.0 ? Vec6(s.z + s.z_rate * tau + (0.5 * tau * tau) * s.z_accel) : s.z;
  out.position_m = z.head<3>();
  out.velocity_mps = z.tail<3>();
  // The reported accuracy: the filter's steady-state error at this status's
  // measurement error (a coasting track's prediction error is not modelled).
  const Vec6 sigma = filter_noise_ratio_ * scaled_measurement_error(p, uncertainty_level(s.status), Vec6::Ones());
  out.position_sigma_m = sigma.head<3>().cwiseAbs();
  out.velocity_sigma_mps = sigma.tail<3>().cwiseAbs();
  return out;
}

}  // namespace cafarm
