#include "logic/deliberative/fallback.hpp"

#include <algorithm>
#include <cmath>

#include "core/frames.hpp"
#include "core/units.hpp"
#include "logic/baseline/resolution.hpp"

namespace cafarm {

PlannedTrajectory predict_host_response(double now_s, const HostNavigation& host, const ManoeuvreCommand& command,
                                        const ResponseModel& m, double duration_s, double dt_s) {
  const Vec3& v0 = host.velocity_mps;
  double chi = std::atan2(v0.y(), v0.x());
  double gamma = std::atan2(-v0.z(), std::hypot(v0.x(), v0.y()));
  double speed = v0.norm();
  const double vv_c = std::clamp(command.vertical_speed_mps, -m.vertical_speed_max_mps, m.vertical_speed_max_mps);
  const double gamma_c = std::atan2(vv_c, std::max(command.ground_speed_mps, 1e-6));
  const double speed_c = std::hypot(command.ground_speed_mps, vv_c);
  const int n = std::max(1, static_cast<int>(std::floor(duration_s / dt_s + 1e-9)));
  std::vector<TrajectoryPoint> points;
  points.reserve(static_cast<std::size_t>(n + 1));
  Vec3 p = host.position_m;
  Vec3 v = v0;
  points.push_back(TrajectoryPoint{now_s, p, v, Vec3::Zero()});
  // The current turn rate from the navigation state's bank (coordinated turn).
  double chi_dot = units::g0 * std::tan(host.roll_rad) / std::max(speed, 1.0);
  for (int k = 1; k <= n; ++k) {
    const double v_safe = std::max(speed, 1.0);
    const double rate_max = std::min(m.turn_rate_max_rad_s, units::g0 * std::tan(m.bank_max_rad) / v_safe);
    const double wanted = std::clamp(wrap_pi(command.track_rad - chi) / m.tau_track_s, -rate_max, rate_max);
    const double accel_max = units::g0 * m.bank_rate_max_rad_s / v_safe;
    chi_dot += std::clamp(wanted - chi_dot, -accel_max * dt_s, accel_max * dt_s);
    chi += dt_s * chi_dot;
    gamma += dt_s * std::clamp((gamma_c - gamma) / m.tau_flight_path_s, -m.flight_path_rate_max_rad_s,
                               m.flight_path_rate_max_rad_s);
    speed += dt_s * std::clamp((speed_c - speed) / m.tau_speed_s, -m.speed_rate_max_mps2, m.speed_rate_max_mps2);
    const Vec3 v_next(speed * std::cos(gamma) * std::cos(chi), speed * std::cos(gamma) * std::sin(chi),
                      -speed * std::sin(gamma));
    p += 0.5 * dt_s * (v + v_next);
    points.push_back(TrajectoryPoint{now_s + k * dt_s, p, v_next, (v_next - v) / dt_s});
    v = v_next;
  }
  return PlannedTrajectory(std::move(points));
}

std::vector<ManoeuvreCommand> fallback_commands(const HostNavigation& host, const EstimatedIntruder& intruder,
                                                const ManoeuvreCommand& reactive, const FallbackParams& params) {
  const Vec3& v = host.velocity_mps;
  const double track = std::atan2(v.y(), v.x());
  const double vg = std::hypot(v.x(), v.y());
  const double vv = -v.z();
  const double climb = params.response.vertical_speed_max_mps;
  std::vector<ManoeuvreCommand> out;
  out.push_back(reactive);
  const Vec3 away = emergency_velocity(intruder.position_m - host.position_m, v);  // eq. 3.6.15
  out.push_back(ManoeuvreCommand{std::hypot(away.x(), away.y()), std::atan2(away.y(), away.x()),
                                 std::clamp(-away.z(), -climb, climb)});
  const double turn = params.turn_rad;
  out.push_back(ManoeuvreCommand{vg, wrap_pi(track + turn), vv});
  out.push_back(ManoeuvreCommand{vg, wrap_pi(track - turn), vv});
  out.push_back(ManoeuvreCommand{vg, track, climb});
  out.push_back(ManoeuvreCommand{vg, track, -climb});
  for (const double side : {turn, -turn})
    for (const double vertical : {climb, -climb}) out.push_back(ManoeuvreCommand{vg, wrap_pi(track + side), vertical});
  return out;
}

double nmac_normalised_miss(const PlannedTrajectory& host, double now_s, const EstimatedIntruder& intruder,
                            double radius_m, double height_m, double horizon_s, double dt_s) {
  const int n = static_cast<int>(std::floor(horizon_s / dt_s + 1e-9));
  double worst = 1e300;
  for (int k = 0; k <= n; ++k) {
    const double tau = k * dt_s;
    const Vec3 d = intruder.position_at(tau) - host.at(now_s + tau).position_m;
    worst = std::min(worst, std::max(std::hypot(d.x(), d.y()) / radius_m, std::fabs(d.z()) / height_m));
  }
  return worst;
}

}  // namespace cafarm
