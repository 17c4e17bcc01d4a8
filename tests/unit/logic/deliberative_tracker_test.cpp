// Unit tests of the deliberative logic's Trajectory Tracker (thesis §6.2.3,
// Figure 6.8, Table 6.1): the PID with saturation and anti-windup against
// hand-computed steps, interpolation of the execution trajectory, the
// feedforward on straight and steady-turn trajectories, and the feedback
// correcting an offset.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/units.hpp"
#include "logic/deliberative/pid.hpp"
#include "logic/deliberative/trajectory_tracker.hpp"

namespace cafarm {
namespace {

const PidGains kAlong{.kp = 2.0, .ki = 1.0, .kd = 8.0, .upper = 15.0, .lower = -15.0};

TEST(DeliberativePid, HandComputedSteps) {
  PidState s;
  // u = 2 * 1 + 0 + 8 * 0.5 = 6; I = 0 + 0.1 * 1 * 1 = 0.1.
  PidStep a = pid_step(kAlong, AntiWindup::clamping, 1.0, s, 1.0, 0.5, 0.1);
  EXPECT_DOUBLE_EQ(a.output, 6.0);
  EXPECT_FALSE(a.saturated);
  EXPECT_DOUBLE_EQ(a.state.integral, 0.1);
  // u = 2 * 1 + 0.1 + 0 = 2.1; I = 0.2.
  PidStep b = pid_step(kAlong, AntiWindup::clamping, 1.0, a.state, 1.0, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(b.output, 2.1);
  EXPECT_NEAR(b.state.integral, 0.2, 1e-15);
  // u = 2 * (-2) + 0.2 + 8 * (-1) = -11.8; I = 0.2 - 0.2 = 0.
  PidStep c = pid_step(kAlong, AntiWindup::clamping, 1.0, b.state, -2.0, -1.0, 0.1);
  EXPECT_NEAR(c.output, -11.8, 1e-15);
  EXPECT_NEAR(c.state.integral, 0.0, 1e-15);
}

TEST(DeliberativePid, SaturationAndClampingAntiWindup) {
  PidState s;
  // u_unsat = 2 * 10 = 20 -> 15; the integral would wind up: held at 0.
  PidStep a = pid_step(kAlong, AntiWindup::clamping, 1.0, s, 10.0, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(a.output, 15.0);
  EXPECT_TRUE(a.saturated);
  EXPECT_DOUBLE_EQ(a.state.integral, 0.0);
  // Saturated low: u_unsat = -20 - 8 = -28 -> -15, integral held.
  PidStep b = pid_step(kAlong, AntiWindup::clamping, 1.0, s, -10.0, -1.0, 0.1);
  EXPECT_DOUBLE_EQ(b.output, -15.0);
  EXPECT_DOUBLE_EQ(b.state.integral, 0.0);
  // Saturated high but the error unwinds (derivative pushes out): integration allowed.
  // u_unsat = 2 * (-1) + 0 + 8 * 3 = 22 -> 15; Ki e = -1 < 0: I = -0.1.
  PidStep c = pid_step(kAlong, AntiWindup::clamping, 1.0, s, -1.0, 3.0, 0.1);
  EXPECT_DOUBLE_EQ(c.output, 15.0);
  EXPECT_DOUBLE_EQ(c.state.integral, -0.1);
}

TEST(DeliberativePid, BackCalculationAntiWindup) {
  PidState s;
  // u_unsat = 20, u = 15: I += 0.1 (1 * 10 + 0.5 * (15 - 20)) = 0.75.
  PidStep a = pid_step(kAlong, AntiWindup::back_calculation, 0.5, s, 10.0, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(a.output, 15.0);
  EXPECT_DOUBLE_EQ(a.state.integral, 0.75);
  // Unsaturated: plain integration.
  PidStep b = pid_step(kAlong, AntiWindup::back_calculation, 0.5, s, 1.0, 0.0, 0.1);
  EXPECT_DOUBLE_EQ(b.output, 2.0);
  EXPECT_DOUBLE_EQ(b.state.integral, 0.1);
}

TEST(DeliberativeTracker, TableSixOneDefaults) {
  const TrackerParams p;
  EXPECT_DOUBLE_EQ(p.period_s(), 0.1);
  EXPECT_DOUBLE_EQ(p.along.kp, 2.0);
  EXPECT_DOUBLE_EQ(p.along.kd, 8.0);
  EXPECT_DOUBLE_EQ(p.along.upper, 15.0);
  EXPECT_NEAR(p.cross.kp / units::deg, 1.0, 1e-12);
  EXPECT_NEAR(p.cross.ki / units::deg, 0.025, 1e-12);
  EXPECT_NEAR(p.cross.kd / units::deg, 5.0, 1e-12);
  EXPECT_NEAR(p.cross.upper / units::deg, 9.0, 1e-12);
  EXPECT_DOUBLE_EQ(p.vertical.kd, 15.0);
  EXPECT_DOUBLE_EQ(p.vertical.lower, -10.0);
}

TEST(DeliberativeTracker, TrajectoryInterpolationAndExtrapolation) {
  const Vec3 p0(100, 200, -3000), v(80, 60, -5);
  const PlannedTrajectory line = PlannedTrajectory::straight_line(10.0, p0, v, 30.0, 0.5);
  EXPECT_DOUBLE_EQ(line.start_s(), 10.0);
  EXPECT_DOUBLE_EQ(line.end_s(), 40.0);
  for (double t : {10.0, 10.2, 17.77, 40.0, 45.0, 5.0}) {
    const TrajectoryPoint q = line.at(t);
    EXPECT_NEAR((q.position_m - (p0 + (t - 10.0) * v)).norm(), 0.0, 1e-9) << t;
    EXPECT_NEAR((q.velocity_mps - v).norm(), 0.0, 1e-12) << t;
  }
  EXPECT_THROW(PlannedTrajectory(std::vector<TrajectoryPoint>{}), std::invalid_argument);
}

TEST(DeliberativeTracker, StraightTrajectoryWithZeroErrorGivesTheFeedforwardOnly) {
  const Vec3 v = ned_velocity(100.0, 30.0 * units::deg, 2.0);
  const PlannedTrajectory line = PlannedTrajectory::straight_line(0.0, Vec3(0, 0, -3000), v, 30.0, 0.1);
  TrackerParams params;
  TrackerState state;
  for (double t : {0.0, 0.35, 12.1}) {
    HostNavigation host;
    host.position_m = line.at(t).position_m;
    host.velocity_mps = v;
    const TrackerStep s = tracker_step(params, state, line, t, host);
    EXPECT_NEAR(s.output.error.error_m.norm(), 0.0, 1e-9);
    EXPECT_NEAR(s.output.error.error_rate_mps.norm(), 0.0, 1e-9);
    EXPECT_NEAR(s.output.command.ground_speed_mps, 100.0, 1e-9);
    EXPECT_NEAR(s.output.command.track_rad, 30.0 * units::deg, 1e-12);
    EXPECT_NEAR(s.output.command.vertical_speed_mps, 2.0, 1e-12);
    EXPECT_NEAR(s.state.along.integral, 0.0, 1e-12);
  }
}

// A level steady turn: radius R about `centre`, clockwise seen from above
// (right turn, chi increasing), speed V.
PlannedTrajectory steady_turn(double speed, double radius, double dt, double duration) {
  std::vector<TrajectoryPoint> pts;
  const double w = speed / radius;
  for (int k = 0; k * dt <= duration + 1e-9; ++k) {
    const double t = k * dt, chi = w * t;
    // Position on the circle with the velocity along chi: centre to the right of the start.
    const Vec3 p(radius * std::sin(chi), radius * (1.0 - std::cos(chi)), -3000.0);
    const Vec3 v(speed * std::cos(chi), speed * std::sin(chi), 0.0);
    const Vec3 a(-speed * w * std::sin(chi), speed * w * std::cos(chi), 0.0);
    pts.push_back(TrajectoryPoint{t, p, v, a});
  }
  return PlannedTrajectory(std::move(pts));
}

TEST(DeliberativeTracker, SteadyTurnWithZeroErrorGivesTheFeedforwardOnly) {
  const double V = 100.0, R = 3000.0;
  const PlannedTrajectory turn = steady_turn(V, R, 0.1, 30.0);
  TrackerParams params;
  TrackerState state;
  for (double t : {0.0, 5.0, 12.3, 29.9}) {
    const TrajectoryPoint q = turn.at(t);
    const DesiredState d = desired_state(q);
    EXPECT_NEAR(d.track_rate_rad_s, V / R, 1e-9);
    HostNavigation host;
    host.position_m = q.position_m;
    host.velocity_mps = q.velocity_mps;
    const TrackerStep s = tracker_step(params, state, turn, t, host);
    EXPECT_NEAR(s.output.error.error_m.norm(), 0.0, 1e-9);
    EXPECT_NEAR(s.output.error.error_rate_mps.norm(), 0.0, 1e-9);
    EXPECT_NEAR(s.output.command.ground_speed_mps, V, 1e-6);
    EXPECT_NEAR(wrap_pi(s.output.command.track_rad - V / R * t), 0.0, 1e-9);
    EXPECT_NEAR(s.output.command.vertical_speed_mps, 0.0, 1e-12);
  }
  // Between samples the Hermite interpolation stays on the circle to well below a metre.
  const TrajectoryPoint mid = turn.at(7.05);
  const Vec3 centre(0.0, R, -3000.0);
  EXPECT_NEAR((mid.position_m - centre).norm(), R, 1e-3);
}

TEST(DeliberativeTracker, OffsetIsCorrectedInTheRightDirections) {
  // Desired: north at 100 m/s, level. Host 5 m right (east), 20 m behind, 10 m above.
  const PlannedTrajectory line =
      PlannedTrajectory::straight_line(0.0, Vec3(0, 0, -3000), Vec3(100, 0, 0), 30.0, 0.1);
  HostNavigation host;
  host.position_m = Vec3(-20.0, 5.0, -3010.0);
  host.velocity_mps = Vec3(100, 0, 0);
  const TrackerStep s = tracker_step(TrackerParams{}, TrackerState{}, line, 0.0, host);
  EXPECT_NEAR(s.output.error.error_m.x(), 20.0, 1e-9);
  EXPECT_NEAR(s.output.error.error_m.y(), -5.0, 1e-9);
  EXPECT_NEAR(s.output.error.error_m.z(), 10.0, 1e-9);
  EXPECT_NEAR(s.output.command.ground_speed_mps, 115.0, 1e-9);       // 2 * 20 = 40 -> +15 (saturated)
  EXPECT_NEAR(s.output.command.track_rad, -5.0 * units::deg, 1e-12);  // 1 deg/m * (-5 m): turn left
  EXPECT_NEAR(s.output.command.vertical_speed_mps, -10.0, 1e-12);     // 1 * 10 m -> descend 10 m/s
}

TEST(DeliberativeTracker, ClosedLoopConvergesFromAnOffset) {
  // A lagged point-mass host (ground speed tau 5 s, track tau 2 s limited to
  // 9 deg/s, vertical speed tau 2 s) starting off a steady-turn trajectory.
  const double V = 100.0;
  const PlannedTrajectory turn = steady_turn(V, 4000.0, 0.1, 120.0);
  TrackerParams params;
  TrackerState state;
  Vec3 p = turn.at(0.0).position_m + Vec3(-30.0, 40.0, -15.0);
  Vec3 v = turn.at(0.0).velocity_mps;
  const double dt = 0.1;
  double final_error = 0.0;
  for (int k = 0; k <= 900; ++k) {
    const double t = k * dt;
    HostNavigation host;
    host.position_m = p;
    host.velocity_mps = v;
    const TrackerStep s = tracker_step(params, state, turn, t, host);
    state = s.state;
    final_error = s.output.error.error_m.norm();
    const ManoeuvreCommand& c = s.output.command;
    const double vg = std::hypot(v.x(), v.y()), chi = std::atan2(v.y(), v.x()), vv = -v.z();
    const double chi_rate = std::clamp(wrap_pi(c.track_rad - chi) / 2.0, -9.0 * units::deg, 9.0 * units::deg);
    v = ned_velocity(vg + dt * (c.ground_speed_mps - vg) / 5.0, chi + dt * chi_rate,
                     vv + dt * (c.vertical_speed_mps - vv) / 2.0);
    p += dt * v;
  }
  EXPECT_LT(final_error, 2.0);
}

}  // namespace
}  // namespace cafarm
