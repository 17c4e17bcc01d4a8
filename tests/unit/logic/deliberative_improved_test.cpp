// Unit tests of the improved deliberative logic's pieces (CAS-<t>-<d>-TPX,
// docs/deliberative.md): the error-budget protected volume, the intruder's
// accelerated prediction, the improved Plan Selector with its sense
// hysteresis, the host-response prediction and the fallback's miss measure,
// the tracker's envelope limit, the track's reported accuracy; and closed
// loops of the improved logic.
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "logic/deliberative/deliberative_logic.hpp"
#include "logic/deliberative/fallback.hpp"
#include "logic/deliberative/trajectory_manager.hpp"
#include "planner/params.hpp"
#include "core/random.hpp"
#include "surveillance/surveillance.hpp"

namespace cafarm {
namespace {

TEST(ImprovedVolume, ZeroMarginsGiveTheThesisAxesBitForBit) {
  planner::PlannerParams p;
  for (const double t : {0.0, 1.0, 7.5, 30.0}) {
    const double g = std::pow(p.growth_factor, t / p.growth_time_constant_s);
    const planner::VolumeAxes axes = planner::protected_volume_axes(p, t);
    EXPECT_EQ(axes.horizontal_m, p.volume_scale * std::sqrt(2.0) * p.separation_horizontal_m * g);  // eq. 5.2.9-5.2.11
    EXPECT_EQ(axes.vertical_m, p.volume_scale * std::sqrt(2.0) * p.separation_vertical_m * g);
  }
}

TEST(ImprovedVolume, MarginsAddToTheSeparationsAndTheOffsetShiftsTheGrowth) {
  planner::PlannerParams p;
  p.volume_margin_horizontal_m = 20.0;
  p.volume_margin_vertical_m = 10.0;
  p.volume_margin_rate_mps = 2.0;
  p.volume_margin_vertical_accel_mps2 = 1.0;
  p.volume_margin_accel_time_max_s = 4.0;
  p.volume_growth_offset_s = 30.0;  // one growth time constant already elapsed: x g
  const double s2 = std::sqrt(2.0);
  const planner::VolumeAxes at0 = planner::protected_volume_axes(p, 0.0);
  EXPECT_NEAR(at0.horizontal_m, s2 * (p.separation_horizontal_m + 20.0) * 2.0, 1e-9);
  EXPECT_NEAR(at0.vertical_m, s2 * (p.separation_vertical_m + 10.0) * 2.0, 1e-9);
  // At 6 s: rate 12 m, acceleration capped at 4 s: 8 m; growth 2^(36/30).
  const planner::VolumeAxes at6 = planner::protected_volume_axes(p, 6.0);
  const double g = std::pow(2.0, 36.0 / 30.0);
  EXPECT_NEAR(at6.horizontal_m, s2 * (p.separation_horizontal_m + 20.0 + 12.0) * g, 1e-9);
  EXPECT_NEAR(at6.vertical_m, s2 * (p.separation_vertical_m + 10.0 + 12.0 + 8.0) * g, 1e-9);
  p.volume_margin_rate_mps = -1.0;
  EXPECT_FALSE(p.validate().empty());
}

TEST(ImprovedPrediction, AccelerationActsUpToItsCapThenTheVelocityHolds) {
  EstimatedIntruder e{Vec3(0, 0, 0), Vec3(100, 0, 0), Vec3(0, 0, -2.0), 5.0};
  EXPECT_NEAR((e.position_at(3.0) - Vec3(300, 0, -9.0)).norm(), 0.0, 1e-12);   // 1/2 a t^2
  // After 5 s: 25 m climbed and 10 m/s up, then straight: 10 s -> 25 + 50.
  EXPECT_NEAR((e.position_at(10.0) - Vec3(1000, 0, -75.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((e.velocity_at(10.0) - Vec3(100, 0, -10.0)).norm(), 0.0, 1e-12);
  const EstimatedIntruder linear{Vec3(1, 2, 3), Vec3(4, 5, 6)};
  EXPECT_EQ(linear.position_at(7.0), Vec3(Vec3(1, 2, 3) + 7.0 * Vec3(4, 5, 6)));  // eq. 5.2.10
}

PlanAssessment candidate(bool safe, double route_m, int sense, double metric) {
  PlanAssessment a;
  a.trajectory_collision_pct = safe ? 0.0 : 40.0;
  a.route_deviation_m = route_m;
  a.sense = sense;
  a.metric = metric;
  return a;
}

TEST(ImprovedSelector, SafeCandidatesWinByRouteDeviationAndKeepTheirSense) {
  const AssessorWeights w;
  bool any_safe = false;
  // The safe candidate closest to the route wins.
  EXPECT_EQ(select_improved_plan({candidate(true, 300, 1, 0), candidate(true, 100, 1, 0), candidate(false, 10, 1, 0.2)},
                                 w, 30.0, false, 0, &any_safe),
            1u);
  EXPECT_TRUE(any_safe);
  // Hysteresis: the other side wins only when nothing on the current side is safe.
  EXPECT_EQ(select_improved_plan({candidate(true, 50, -1, 0), candidate(true, 400, 1, 0)}, w, 30.0, true, 1), 1u);
  EXPECT_EQ(select_improved_plan({candidate(true, 50, -1, 0), candidate(true, 400, 1, 0)}, w, 30.0, false, 1), 0u);
  EXPECT_EQ(select_improved_plan({candidate(true, 50, -1, 0), candidate(false, 10, 1, 0.1)}, w, 30.0, true, 1), 0u);
  // Nothing safe: the smallest thesis metric, and any_safe says so.
  EXPECT_EQ(select_improved_plan({candidate(false, 10, 1, 0.5), candidate(false, 900, 1, 0.2)}, w, 30.0, true, 1,
                                 &any_safe),
            1u);
  EXPECT_FALSE(any_safe);
  // A plan the host is far from is not safe.
  PlanAssessment far = candidate(true, 10, 1, 0);
  far.deviation_m = 50.0;
  EXPECT_EQ(select_improved_plan({far, candidate(true, 500, 1, 0)}, w, 30.0, false, 0), 1u);
}

TEST(ImprovedAssessor, SenseTellsWhichWayThePlanPassesTheIntruder) {
  const planner::PlannerParams p;
  const ConflictDetectionParams detection;
  const AssessorWeights w;
  // Head-on; the plan climbs 150 m over the intruder's level: passes above.
  const ResolutionPlan above = straight_line_plan(0.0, Vec3(0, 0, -3150), Vec3(100, 0, 0), 30.0, 0.1);
  const EstimatedIntruder level{Vec3(4000, 0, -3000), Vec3(-100, 0, 0)};
  EXPECT_EQ(assess_plan(above, 0.0, Vec3(0, 0, -3150), level, detection, p, w).sense, 1);
  const ResolutionPlan below = straight_line_plan(0.0, Vec3(0, 0, -2850), Vec3(100, 0, 0), 30.0, 0.1);
  EXPECT_EQ(assess_plan(below, 0.0, Vec3(0, 0, -2850), level, detection, p, w).sense, -1);
  // Level, 600 m to the east of the intruder's line: a horizontal sense, opposite on the other side.
  const ResolutionPlan east = straight_line_plan(0.0, Vec3(0, 600, -3000), Vec3(100, 0, 0), 30.0, 0.1);
  const ResolutionPlan west = straight_line_plan(0.0, Vec3(0, -600, -3000), Vec3(100, 0, 0), 30.0, 0.1);
  const int s_east = assess_plan(east, 0.0, Vec3(0, 600, -3000), level, detection, p, w).sense;
  const int s_west = assess_plan(west, 0.0, Vec3(0, -600, -3000), level, detection, p, w).sense;
  EXPECT_EQ(std::abs(s_east), 2);
  EXPECT_EQ(s_east, -s_west);
  // Route deviation: the mean distance from the route over the horizon.
  const RouteState route{Vec3(0, 0, -3000), Vec3(100, 0, 0), 0.0};
  EXPECT_NEAR(assess_plan(east, 0.0, Vec3(0, 600, -3000), level, detection, p, w, 0.5, &route).route_deviation_m,
              600.0, 1e-9);
}

HostNavigation level_host(double speed_mps) {
  HostNavigation h;
  h.position_m = Vec3(0, 0, -3000);
  h.velocity_mps = Vec3(speed_mps, 0, 0);
  h.airspeed_mps = speed_mps;
  return h;
}

TEST(HostResponse, TheCurrentCommandIsFlownStraight) {
  const HostNavigation h = level_host(120.0);
  const PlannedTrajectory t = predict_host_response(0.0, h, ManoeuvreCommand{120.0, 0.0, 0.0}, ResponseModel{}, 20.0, 0.1);
  EXPECT_NEAR((t.at(20.0).position_m - Vec3(2400, 0, -3000)).norm(), 0.0, 1e-6);
}

TEST(HostResponse, ATurnIsBoundedByTheBankLimitAndRampedByTheBankRate) {
  const double v = 120.0;
  const ResponseModel m;
  const PlannedTrajectory t =
      predict_host_response(0.0, level_host(v), ManoeuvreCommand{v, 179.0 * units::deg, 0.0}, m, 30.0, 0.1);
  const double rate_max = units::g0 * std::tan(m.bank_max_rad) / v;  // 4.7 deg/s, below the 9 deg/s of Table 3.7
  double previous_track = 0.0, largest_rate = 0.0;
  for (double time = 0.1; time <= 10.0; time += 0.1) {
    const Vec3 vel = t.at(time).velocity_mps;
    const double track = std::atan2(vel.y(), vel.x());
    largest_rate = std::max(largest_rate, (track - previous_track) / 0.1);
    previous_track = track;
    EXPECT_NEAR(vel.norm(), v, 1e-6);  // speed held
  }
  EXPECT_LE(largest_rate, rate_max * (1.0 + 1e-9));
  EXPECT_GT(largest_rate, 0.95 * rate_max);
  // The bank-rate ramp: after 1 s the turn rate is at most g mu-dot_max / V * 1 s.
  const Vec3 v1 = t.at(1.0).velocity_mps, v09 = t.at(0.9).velocity_mps;
  EXPECT_LE((std::atan2(v1.y(), v1.x()) - std::atan2(v09.y(), v09.x())) / 0.1,
            units::g0 * m.bank_rate_max_rad_s / v * 1.0 + 1e-9);
}

TEST(HostResponse, AClimbIsLimitedByTheFlightPathRate) {
  const double v = 120.0;
  const ResponseModel m;
  const PlannedTrajectory t =
      predict_host_response(0.0, level_host(v), ManoeuvreCommand{v, 0.0, 20.0}, m, 30.0, 0.1);
  // The command's 20 m/s is above the 2000 ft/min envelope: it ends at 10.16 m/s.
  EXPECT_NEAR(-t.at(30.0).velocity_mps.z(), m.vertical_speed_max_mps, 0.05);
  // gamma-dot <= 0.582 deg/s: after 2 s, gamma <= 1.164 deg.
  const Vec3 v2 = t.at(2.0).velocity_mps;
  EXPECT_LE(std::atan2(-v2.z(), v2.x()), 2.0 * m.flight_path_rate_max_rad_s + 1e-9);
}

TEST(Fallback, NormalisedMissIsTheDistanceFromTheNmacCylinder) {
  const PlannedTrajectory host = PlannedTrajectory::straight_line(0.0, Vec3(0, 0, 0), Vec3(100, 0, 0), 30.0, 0.1);
  const double r = 500.0 * units::ft, h = 100.0 * units::ft;
  // Head-on, 200 ft vertical offset: twice the cylinder's height at the closest point.
  const EstimatedIntruder above{Vec3(2000, 0, -200.0 * units::ft), Vec3(-100, 0, 0)};
  EXPECT_NEAR(nmac_normalised_miss(host, 0.0, above, r, h, 30.0, 0.1), 2.0, 1e-9);
  // Parallel 250 ft to the side, level: half the radius, an NMAC.
  const EstimatedIntruder side{Vec3(0, 250.0 * units::ft, 0), Vec3(100, 0, 0)};
  EXPECT_NEAR(nmac_normalised_miss(host, 0.0, side, r, h, 30.0, 0.1), 0.5, 1e-9);
}

TEST(Fallback, CommandsStartWithTheReactiveOneAndCoverTurnsAndClimbs) {
  const HostNavigation h = level_host(120.0);
  const EstimatedIntruder intruder{Vec3(3000, 0, -3000), Vec3(-100, 0, 0)};
  const ManoeuvreCommand reactive{120.0, 0.3, 2.0};
  const FallbackParams f;
  const std::vector<ManoeuvreCommand> c = fallback_commands(h, intruder, reactive, f);
  ASSERT_EQ(c.size(), 10u);
  EXPECT_DOUBLE_EQ(c[0].track_rad, 0.3);
  EXPECT_NEAR(std::fabs(c[1].track_rad), M_PI, 1e-9);  // straight away from the intruder (eq. 3.6.15)
  EXPECT_NEAR(c[2].track_rad, f.turn_rad, 1e-12);
  EXPECT_NEAR(c[3].track_rad, -f.turn_rad, 1e-12);
  EXPECT_DOUBLE_EQ(c[4].vertical_speed_mps, f.response.vertical_speed_max_mps);
  EXPECT_DOUBLE_EQ(c[5].vertical_speed_mps, -f.response.vertical_speed_max_mps);
}

TEST(TrackerEnvelope, TheVerticalCommandStaysInTheHostEnvelope) {
  TrackerParams p;
  // Desired: climbing at 12 m/s (above 2000 ft/min = 10.16 m/s) from 50 m below.
  std::vector<TrajectoryPoint> pts;
  for (int k = 0; k <= 100; ++k) pts.push_back({k * 0.1, Vec3(10.0 * k, 0, -3000 - 1.2 * k), Vec3(100, 0, -12), Vec3::Zero()});
  const PlannedTrajectory plan(pts);
  HostNavigation h = level_host(100.0);
  h.position_m = Vec3(0, 0, -2950);
  const TrackerStep thesis = tracker_step(p, TrackerState{}, plan, 0.0, h);
  EXPECT_DOUBLE_EQ(thesis.output.command.vertical_speed_mps, p.vertical_speed_limit_mps);
  // The thesis's anti-windup integrates on (its own feedback is within +-10 m/s here) ...
  p.vertical.kp = 0.0;
  p.vertical.kd = 0.0;
  const TrackerStep a = tracker_step(p, TrackerState{}, plan, 0.0, h);
  EXPECT_NE(a.state.vertical.integral, 0.0);
  // ... the envelope-aware integration holds the integral at the envelope.
  p.envelope_aware_integration = true;
  const TrackerStep b = tracker_step(p, TrackerState{}, plan, 0.0, h);
  EXPECT_EQ(b.state.vertical.integral, 0.0);
  EXPECT_DOUBLE_EQ(b.output.command.vertical_speed_mps, p.vertical_speed_limit_mps);
}

TEST(TrackAccuracy, FilterNoiseRatioMatchesTheAnalyticCases) {
  // alpha = 1, beta = gamma = 0: the output is the measurement.
  EXPECT_NEAR(filter_noise_ratio(1.0, 0.0, 0.0), 1.0, 1e-9);
  // alpha filter alone (beta = gamma = 0): variance ratio alpha / (2 - alpha).
  EXPECT_NEAR(filter_noise_ratio(0.4, 0.0, 0.0), std::sqrt(0.4 / 1.6), 1e-9);
  // alpha-beta (Kalata): variance ratio (2 a^2 + 2 b - 3 a b) / (a (4 - 2 a - b)).
  const double a = 0.4, b = 0.1;
  EXPECT_NEAR(filter_noise_ratio(a, b, 0.0), std::sqrt((2 * a * a + 2 * b - 3 * a * b) / (a * (4 - 2 * a - b))), 1e-9);
  // The shipped gains filter: below 1, above the alpha-only ratio.
  const double shipped = filter_noise_ratio(0.4, 0.1, 0.01);
  EXPECT_LT(shipped, 1.0);
  EXPECT_GT(shipped, std::sqrt(0.4 / 1.6));
}

TEST(TrackAccuracy, TheTrackReportsItsSigmaOnlyWithNoise) {
  RandomStream noise(7, 0, streams::surveillance);
  HostNavigation host = level_host(100.0);
  IntruderTruth intruder{Vec3(3000, 0, -3000), Vec3(-100, 0, 0)};
  SurveillanceModel ideal(SurveillanceParams::ideal());
  auto s0 = ideal.initial_state();
  const Track t0 = ideal.step(s0, host, intruder, noise, 0.0, 0.1);
  EXPECT_EQ(t0.position_sigma_m, Vec3::Zero());
  SurveillanceModel noisy(SurveillanceParams::noisy(3.0));
  auto s1 = noisy.initial_state();
  Track t1;
  for (int k = 0; k < 30; ++k) t1 = noisy.step(s1, host, intruder, noise, 0.1 * k, 0.1);
  ASSERT_NE(t1.status, TrackStatus::no_track);
  const SurveillanceParams& p = noisy.params();
  const double expected = filter_noise_ratio(p.alpha, p.beta, p.gamma) * 3.0 * noisy.uncertainty_level(t1.status);
  EXPECT_NEAR(t1.position_sigma_m.z(), expected * p.sigma_down_m, 1e-9);
  EXPECT_NEAR(t1.velocity_sigma_mps.x(), expected * p.sigma_north_mps, 1e-9);
}

}  // namespace
}  // namespace cafarm
