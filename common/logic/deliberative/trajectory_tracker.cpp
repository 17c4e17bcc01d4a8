#include "logic/deliberative/trajectory_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cafarm {

PlannedTrajectory::PlannedTrajectory(std::vector<TrajectoryPoint> points) : points_(std::move(points)) {
  if (points_.empty()) throw std::invalid_argument("PlannedTrajectory: no samples");
  for (std::size_t i = 1; i < points_.size(); ++i) {
    if (!(points_[i].t_s > points_[i - 1].t_s)) throw std::invalid_argument("PlannedTrajectory: times must increase");
  }
}

PlannedTrajectory PlannedTrajectory::straight_line(double t0_s, const Vec3& position_m, const Vec3& velocity_mps,
                                                   double duration_s, double dt_s) {
  const int n = std::max(1, static_cast<int>(std::floor(duration_s / dt_s + 1e-9)));
  std::vector<TrajectoryPoint> pts;
  pts.reserve(static_cast<std::size_t>(n + 1));
  for (int k = 0; k <= n; ++k) {
    const double tau = k * dt_s;
    pts.push_back(TrajectoryPoint{t0_s + tau, position_m + tau * velocity_mps, velocity_mps, Vec3::Zero()});
  }
  return PlannedTrajectory(std::move(pts));
}

TrajectoryPoint PlannedTrajectory::at(double t_s) const {
  const TrajectoryPoint& first = points_.front();
  const TrajectoryPoint& last = points_.back();
  // At an end sample: that sample; outside: constant velocity from the nearest end.
  if (t_s == first.t_s) return first;
  if (t_s == last.t_s) return last;
  if (t_s < first.t_s || t_s > last.t_s) {
    const TrajectoryPoint& end = t_s < first.t_s ? first : last;
    return TrajectoryPoint{t_s, end.position_m + (t_s - end.t_s) * end.velocity_mps, end.velocity_mps, Vec3::Zero()};
  }
  const auto it = std::upper_bound(points_.begin(), points_.end(), t_s,
                                   [](double t, const TrajectoryPoint& p) { return t < p.t_s; });
  const TrajectoryPoint& b = *it;
  const TrajectoryPoint& a = *(it - 1);
  const double h = b.t_s - a.t_s;
  const double s = (t_s - a.t_s) / h;
  // Cubic Hermite basis.
  const double h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
  const double h10 = s * (1.0 - s) * (1.0 - s);
  const double h01 = s * s * (3.0 - 2.0 * s);
  const double h11 = s * s * (s - 1.0);
  TrajectoryPoint out;
  out.t_s = t_s;
  out.position_m = h00 * a.position_m + h10 * h * a.velocity_mps + h01 * b.position_m + h11 * h * b.velocity_mps;
  out.velocity_mps = (1.0 - s) * a.velocity_mps + s * b.velocity_mps;
  out.acceleration_mps2 = (1.0 - s) * a.acceleration_mps2 + s * b.acceleration_mps2;
  return out;
}

DesiredState desired_state(const TrajectoryPoint& point) {
  DesiredState d;
  d.position_m = point.position_m;
  d.velocity_mps = point.velocity_mps;
  const Vec3& v = point.velocity_mps;
  const Vec3& a = point.acceleration_mps2;
  const double vh2 = v.x() * v.x() + v.y() * v.y();
  d.horizontal_speed_mps = std::sqrt(vh2);
  d.track_rad = std::atan2(v.y(), v.x());
  d.vertical_speed_mps = -v.z();
  // chi = atan2(v_E, v_N)  =>  chi-dot = (v_N a_E - v_E a_N) / V_H^2.
  d.track_rate_rad_s = vh2 > 1e-6 ? (v.x() * a.y() - v.y() * a.x()) / vh2 : 0.0;
  return d;
}

TrackingError tracking_error(const DesiredState& desired, const Vec3& host_position_m,
                             const Vec3& host_velocity_mps) {
  const double c = std::cos(desired.track_rad), s = std::sin(desired.track_rad);
  const double w = desired.track_rate_rad_s;
  Mat3 C;  // C_R^D: rotation by chi_d about the down axis (eq. 6.2.5)
  C << c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0;
  Mat3 C_dot;  // eq. 6.2.5 (its third row is zero: the z axis does not rotate)
  C_dot << -w * s, w * c, 0.0, -w * c, -w * s, 0.0, 0.0, 0.0, 0.0;
  const Vec3 dp = desired.position_m - host_position_m;
  TrackingError e;
  e.error_m = C * dp;                                                            // eq. 6.2.2
  e.error_rate_mps = C * (desired.velocity_mps - host_velocity_mps) + C_dot * dp;  // eq. 6.2.3
  return e;
}

TrackerStep tracker_step(const TrackerParams& params, const TrackerState& state,
                         const PlannedTrajectory& execution, double time_s, const HostNavigation& host) {
  TrackerStep step{state, TrackerOutput{}};
  const DesiredState d = desired_state(execution.at(time_s));
  const TrackingError e = tracking_error(d, host.position_m, host.velocity_mps);
  const double dt = params.period_s();
  const PidStep ux = pid_step(params.along, params.anti_windup, params.back_calculation_gain, state.along,
                              e.error_m.x(), e.error_rate_mps.x(), dt);
  const PidStep uy = pid_step(params.cross, params.anti_windup, params.back_calculation_gain, state.cross,
                              e.error_m.y(), e.error_rate_mps.y(), dt);
  PidStep uz = pid_step(params.vertical, params.anti_windup, params.back_calculation_gain, state.vertical,
                        e.error_m.z(), e.error_rate_mps.z(), dt);
  // The host's vertical-speed envelope. V_V = V_V,d - u_z, so a command at the
  // upper limit with e_z < 0 (host below the plan: u_z < 0 growing) is winding up.
  const double vv_unlimited = d.vertical_speed_mps - uz.output;
  const double vv_limit = params.vertical_speed_limit_mps;
  const double vv = std::clamp(vv_unlimited, -vv_limit, vv_limit);
  if (params.envelope_aware_integration && vv != vv_unlimited) {
    const double integrand = params.vertical.ki * e.error_m.z();
    const bool winding_up = (vv_unlimited > vv_limit && integrand < 0.0) || (vv_unlimited < -vv_limit && integrand > 0.0);
    if (winding_up) uz.state = state.vertical;  // hold the integral
  }
  step.state.along = ux.state;
  step.state.cross = uy.state;
  step.state.vertical = uz.state;
  TrackerOutput& out = step.output;
  out.error = e;
  out.feedforward = ManoeuvreCommand{d.horizontal_speed_mps, d.track_rad, d.vertical_speed_mps};
  out.command.ground_speed_mps = std::max(0.0, d.horizontal_speed_mps + ux.output);
  out.command.track_rad = wrap_pi(d.track_rad + uy.output);
  out.command.vertical_speed_mps = vv;  // e_z is down, V_V up
  return step;
}

}  // namespace cafarm
