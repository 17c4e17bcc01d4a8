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

}  // namespace

SphericalCoordinates to_spherical(const Vec3& p_m) {
  SphericalCoordinates s;
  s.range_m = p_m.norm();
  s.azimuth_rad = std::atan2(p_m.y(), p_m.x());
  // Clamp against |z| / r > 1 by rounding.
  s.elevation_rad = s.range_m > 0.0 ? -std::asin(std::fmax(-1.0, std::fmin(1.0, p_m.z() / s.range_m))) : 0.0;
  return s;
}

const params::Registry<SurveillanceParams>& surveillance_registry() {
  using namespace params;
  static const Registry<SurveillanceParams> r = [] {
    Registry<SurveillanceParams> g;
    auto num = [&g](const std::string& key, const std::string& member, auto access, Decl d) {
      g.number(key, member, access, d);
    };
    num("for_range_nm", "for_range_m", [](auto& p) -> auto& { return p.for_range_m; },
        {.unit = unit::nm, .lo = 0, .hi = 1000, .lo_open = true, .doc = "r_max: FOR range limit", .ref = "eq. 3.5.12, Table 3.4"});
    num("for_azimuth_deg", "for_azimuth_rad", [](auto& p) -> auto& { return p.for_azimuth_rad; },
        {.unit = unit::deg, .lo = 0, .hi = 180, .lo_open = true, .doc = "Phi_lim: FOR azimuth limit", .ref = "eq. 3.5.12, Table 3.4"});
    num("for_elevation_deg", "for_elevation_rad", [](auto& p) -> auto& { return p.for_elevation_rad; },
        {.unit = unit::deg, .lo = 0, .hi = 90, .lo_open = true, .doc = "Theta_lim: FOR elevation limit", .ref = "eq. 3.5.12, Table 3.4"});
    for (const auto& [axis, get] : {std::pair{"north", 0}, {"east", 1}, {"down", 2}}) {
      const int k = get;
      num(std::string("sigma_") + axis + "_ft", std::string("sigma_") + axis + "_m",
          [k](auto& p) -> auto& { return k == 0 ? p.sigma_north_m : k == 1 ? p.sigma_east_m : p.sigma_down_m; },
          {.unit = unit::ft, .lo = 0, .hi = 1e5, .doc = "position measurement error, 1 sigma, per level of noise", .ref = "eq. 3.5.13, Table 3.5"});
    }
    for (const auto& [axis, get] : {std::pair{"north", 0}, {"east", 1}, {"down", 2}}) {
      const int k = get;
      num(std::string("sigma_") + axis + "_ft_s", std::string("sigma_") + axis + "_mps",
          [k](auto& p) -> auto& { return k == 0 ? p.sigma_north_mps : k == 1 ? p.sigma_east_mps : p.sigma_down_mps; },
          {.unit = unit::ft_s, .lo = 0, .hi = 1e4, .doc = "velocity measurement error, 1 sigma, per level of noise", .ref = "eq. 3.5.13, Table 3.5"});
    }
    num("ul_new_track", "ul_new_track", [](auto& p) -> auto& { return p.ul_new_track; },
        {.lo = 0, .hi = 100, .doc = "uncertainty level UL of New_Track (open)", .ref = "eq. 3.5.13"});
    num("ul_updated_track", "ul_updated_track", [](auto& p) -> auto& { return p.ul_updated_track; },
        {.lo = 0, .hi = 100, .doc = "uncertainty level UL of Updated_Track (open)", .ref = "eq. 3.5.13"});
    num("ul_predicted_track", "ul_predicted_track", [](auto& p) -> auto& { return p.ul_predicted_track; },
        {.lo = 0, .hi = 100, .doc = "uncertainty level UL of Predicted_Track (open)", .ref = "eq. 3.5.13"});
    num("tracker_update_interval_s", "tracker_update_interval_s", [](auto& p) -> auto& { return p.tracker_update_interval_s; },
        {.unit = unit::s, .lo = 0, .hi = 1e6, .lo_open = true, .doc = "track status update interval (footnote: 1-5 s)", .ref = "§3.5.3"});
    num("valid_measurement_fraction", "valid_measurement_fraction",
        [](auto& p) -> auto& { return p.valid_measurement_fraction; },
        {.lo = 0, .hi = 1, .lo_open = true, .doc = "share of a window's samples inside the FOR for a valid measurement", .ref = "Figure 3.17"});
    num("max_predicted_time_s", "max_predicted_time_s", [](auto& p) -> auto& { return p.max_predicted_time_s; },
        {.unit = unit::s, .lo = 0, .hi = 600, .doc = "Predicted_Track this long drops the track", .ref = "Figure 3.17"});
    // Stability region of the steady-state alpha-beta-gamma filter (relations in validate()).
    num("alpha", "alpha", [](auto& p) -> auto& { return p.alpha; },
        {.lo = 0, .hi = 1, .lo_open = true, .doc = "filter gain alpha (<= 1: no over-correction)", .ref = "eq. 3.5.15"});
    num("beta", "beta", [](auto& p) -> auto& { return p.beta; },
        {.lo = 0, .hi = 4, .hi_open = true, .doc = "filter gain beta (< 4 - 2 alpha)", .ref = "eq. 3.5.15"});
    num("gamma", "gamma", [](auto& p) -> auto& { return p.gamma; },
        {.lo = 0, .hi = 8, .hi_open = true, .doc = "filter gain gamma (0 or < 4 alpha beta / (2 - alpha))", .ref = "eq. 3.5.15"});
    g.choice("filter_rate", "filter_rate", [](auto& p) -> auto& { return p.filter_rate; },
             {"every_measurement", "every_tracker_update"}, "when the filter runs", "§3.5.3");
    return g;
  }();
  return r;
}

std::vector<std::string> SurveillanceParams::validate() const {
  std::vector<std::string> e = surveillance_registry().validate(*this, "surveillance.");
  check(e, std::isfinite(noise_level) && noise_level >= 0.0,
        "surveillance.noise_level = " + number_text(noise_level) + ": allowed >= 0 (kappa)");
  check(e, for_frame == ForFrame::body_fixed || for_frame == ForFrame::roll_stabilised,
        "surveillance.for_frame: allowed body_fixed or roll_stabilised");
  check(e, !(beta >= 4.0 - 2.0 * alpha), "surveillance.beta = " + number_text(beta) + ": allowed < 4 - 2 alpha");
  check(e, gamma == 0.0 || gamma < 4.0 * alpha * beta / (2.0 - alpha),
        "surveillance.gamma = " + number_text(gamma) + ": allowed 0 or < 4 alpha beta / (2 - alpha)");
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
