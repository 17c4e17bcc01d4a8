// Unit tests of the surveillance and tracking model (thesis §3.5).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include <Eigen/Dense>

#include "core/random.hpp"
#include "core/units.hpp"
#include "surveillance/surveillance.hpp"

namespace cafarm {
namespace {

constexpr double kDeg = units::deg;
constexpr double kDt = 0.1;

HostNavigation host_at(const Vec3& position_m, double roll_rad, double pitch_rad, double yaw_rad) {
  HostNavigation h;
  h.position_m = position_m;
  h.roll_rad = roll_rad;
  h.pitch_rad = pitch_rad;
  h.yaw_rad = yaw_rad;
  return h;
}

IntruderTruth intruder_at(const Vec3& position_m, const Vec3& velocity_mps = Vec3::Zero()) {
  IntruderTruth i;
  i.position_m = position_m;
  i.velocity_mps = velocity_mps;
  return i;
}

// Direction in body axes from azimuth and elevation (inverse of eq. 3.5.11).
Vec3 from_spherical(double r, double az, double el) {
  return Vec3(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az), -r * std::sin(el));
}

// ---------------------------------------------------------------- geometry

TEST(SurveillanceGeometry, SphericalCoordinatesOfHandComputedPoints) {
  SphericalCoordinates s = to_spherical(Vec3(1000.0, 0.0, 0.0));
  EXPECT_DOUBLE_EQ(s.range_m, 1000.0);
  EXPECT_DOUBLE_EQ(s.azimuth_rad, 0.0);
  EXPECT_DOUBLE_EQ(s.elevation_rad, 0.0);

  s = to_spherical(Vec3(3.0, 4.0, -12.0));  // right and above
  EXPECT_DOUBLE_EQ(s.range_m, 13.0);
  EXPECT_NEAR(s.azimuth_rad, std::atan(4.0 / 3.0), 1e-15);
  EXPECT_NEAR(s.elevation_rad, std::asin(12.0 / 13.0), 1e-15);

  s = to_spherical(Vec3(1.0, -1.0, 0.0));  // left
  EXPECT_NEAR(s.azimuth_rad, -45.0 * kDeg, 1e-15);

  s = to_spherical(Vec3(-1.0, 1.0, 0.0));  // behind the right wing: beyond +90 deg
  EXPECT_NEAR(s.azimuth_rad, 135.0 * kDeg, 1e-15);

  s = to_spherical(Vec3(-5.0, 0.0, 0.0));
  EXPECT_NEAR(std::fabs(s.azimuth_rad), M_PI, 1e-15);

  s = to_spherical(Vec3(0.0, 0.0, 7.0));  // straight down
  EXPECT_NEAR(s.elevation_rad, -90.0 * kDeg, 1e-15);

  s = to_spherical(Vec3::Zero());
  EXPECT_EQ(s.range_m, 0.0);
  EXPECT_EQ(s.elevation_rad, 0.0);
}

TEST(SurveillanceGeometry, BodyFrameRelativePosition) {
  const SurveillanceModel model(SurveillanceParams::limited_for());
  // Host heading east at (100, 200, -3000): an intruder 1000 m east is dead ahead.
  const HostNavigation h = host_at(Vec3(100.0, 200.0, -3000.0), 0.0, 0.0, 90.0 * kDeg);
  Vec3 p = model.sensor_frame_position(h, Vec3(100.0, 1200.0, -3000.0));
  EXPECT_NEAR(p.x(), 1000.0, 1e-9);
  EXPECT_NEAR(p.y(), 0.0, 1e-9);
  EXPECT_NEAR(p.z(), 0.0, 1e-9);
  // 1000 m north of it is on the left wing (azimuth -90 deg).
  p = model.sensor_frame_position(h, Vec3(1100.0, 200.0, -3000.0));
  EXPECT_NEAR(p.y(), -1000.0, 1e-9);
  EXPECT_NEAR(to_spherical(p).azimuth_rad, -90.0 * kDeg, 1e-12);
  // Nose up 10 deg: a level target ahead appears 10 deg below the body x axis.
  const HostNavigation up = host_at(Vec3::Zero(), 0.0, 10.0 * kDeg, 0.0);
  EXPECT_NEAR(to_spherical(model.sensor_frame_position(up, Vec3(1000.0, 0.0, 0.0))).elevation_rad, -10.0 * kDeg,
              1e-12);
}

// ---------------------------------------------------------------- FOR gating

class ForGating : public ::testing::Test {
 protected:
  SurveillanceModel model{SurveillanceParams::limited_for()};
  const HostNavigation level = host_at(Vec3(500.0, -300.0, -2000.0), 0.0, 0.0, 0.0);
  bool in(const HostNavigation& h, const Vec3& relative_ned) const {
    return model.in_field_of_regard(to_spherical(model.sensor_frame_position(h, h.position_m + relative_ned)));
  }
};

TEST_F(ForGating, RangeLimitIsInclusive) {
  const double r = 5.0 * units::nm;
  EXPECT_TRUE(in(level, Vec3(r, 0.0, 0.0)));
  EXPECT_TRUE(in(level, Vec3(r - 0.01, 0.0, 0.0)));
  EXPECT_FALSE(in(level, Vec3(r + 0.01, 0.0, 0.0)));
  EXPECT_FALSE(in(level, Vec3(0.0, r + 0.01, 0.0)));
  EXPECT_TRUE(in(level, Vec3(0.0, r - 0.01, 0.0)));
}

TEST_F(ForGating, LimitsAreInclusiveExactlyAtTheLimit) {
  const double r = 5.0 * units::nm, az = 110.0 * kDeg, el = 15.0 * kDeg;
  EXPECT_TRUE(model.in_field_of_regard({r, az, el}));
  EXPECT_TRUE(model.in_field_of_regard({r, -az, -el}));
  EXPECT_FALSE(model.in_field_of_regard({std::nextafter(r, 2 * r), 0.0, 0.0}));
  EXPECT_FALSE(model.in_field_of_regard({1000.0, std::nextafter(az, 4.0), 0.0}));
  EXPECT_FALSE(model.in_field_of_regard({1000.0, -std::nextafter(az, 4.0), 0.0}));
  EXPECT_FALSE(model.in_field_of_regard({1000.0, 0.0, std::nextafter(el, 1.0)}));
  EXPECT_FALSE(model.in_field_of_regard({1000.0, 0.0, -std::nextafter(el, 1.0)}));
}

TEST_F(ForGating, AzimuthLimitBothSides) {
  const double eps = 1e-6;
  for (double sign : {1.0, -1.0}) {
    EXPECT_TRUE(in(level, from_spherical(3000.0, sign * (110.0 * kDeg - eps), 0.0))) << sign;
    EXPECT_FALSE(in(level, from_spherical(3000.0, sign * (110.0 * kDeg + eps), 0.0))) << sign;
    EXPECT_TRUE(in(level, from_spherical(3000.0, sign * 100.0 * kDeg, 0.0))) << sign;
  }
  EXPECT_FALSE(in(level, Vec3(-3000.0, 0.0, 0.0)));  // dead astern
}

TEST_F(ForGating, ElevationLimitBothSides) {
  const double eps = 1e-6;
  for (double sign : {1.0, -1.0}) {
    EXPECT_TRUE(in(level, from_spherical(3000.0, 0.0, sign * (15.0 * kDeg - eps)))) << sign;
    EXPECT_FALSE(in(level, from_spherical(3000.0, 0.0, sign * (15.0 * kDeg + eps)))) << sign;
    // Also off the nose, at azimuth 100 deg.
    EXPECT_TRUE(in(level, from_spherical(3000.0, 100.0 * kDeg, sign * (15.0 * kDeg - eps)))) << sign;
    EXPECT_FALSE(in(level, from_spherical(3000.0, 100.0 * kDeg, sign * (15.0 * kDeg + eps)))) << sign;
  }
}

TEST_F(ForGating, BankedHostBodyFixedVersusRollStabilised) {
  SurveillanceParams stab_params = SurveillanceParams::limited_for();
  stab_params.for_frame = ForFrame::roll_stabilised;
  const SurveillanceModel stab(stab_params);
  auto in_stab = [&](const HostNavigation& h, const Vec3& rel) {
    return stab.in_field_of_regard(to_spherical(stab.sensor_frame_position(h, h.position_m + rel)));
  };
  const double r = 3000.0;
  for (double sign : {1.0, -1.0}) {  // right bank / right target, left bank / left target
    const HostNavigation banked = host_at(level.position_m, sign * 30.0 * kDeg, 0.0, 0.0);
    // On the horizon abeam: body-fixed elevation = bank angle 30 deg -> outside;
    // roll-stabilised elevation 0 -> inside.
    const Vec3 abeam(0.0, sign * r, 0.0);
    EXPECT_NEAR(to_spherical(model.sensor_frame_position(banked, banked.position_m + abeam)).elevation_rad,
                30.0 * kDeg, 1e-12);
    EXPECT_FALSE(in(banked, abeam));
    EXPECT_TRUE(in_stab(banked, abeam));
    // 40 deg below the horizon abeam: body-fixed -10 deg -> inside; stabilised -40 -> outside.
    const Vec3 low(0.0, sign * r * std::cos(40.0 * kDeg), r * std::sin(40.0 * kDeg));
    EXPECT_NEAR(to_spherical(model.sensor_frame_position(banked, banked.position_m + low)).elevation_rad,
                -10.0 * kDeg, 1e-12);
    EXPECT_TRUE(in(banked, low));
    EXPECT_FALSE(in_stab(banked, low));
    // Just around the limit in the banked body frame: horizon elevation 30 deg,
    // a target 15 deg (+-eps) below the horizon abeam sits at body elevation 15 deg.
    const double eps = 1e-6;
    const double below_in = 15.0 * kDeg + eps, below_out = 15.0 * kDeg - eps;
    EXPECT_TRUE(in(banked, Vec3(0.0, sign * r * std::cos(below_in), r * std::sin(below_in))));
    EXPECT_FALSE(in(banked, Vec3(0.0, sign * r * std::cos(below_out), r * std::sin(below_out))));
    // The roll-stabilised frame keeps pitch: nose up 20 deg, level target ahead -> outside.
    const HostNavigation pitched = host_at(level.position_m, sign * 30.0 * kDeg, 20.0 * kDeg, 0.0);
    EXPECT_FALSE(in_stab(pitched, Vec3(r, 0.0, 0.0)));
  }
}

TEST_F(ForGating, StepReportsDeltaForAndWithoutForEverythingIsValid) {
  RandomStream rng(1, 0, streams::surveillance);
  SurveillanceModel::State s = model.initial_state();
  const IntruderTruth outside = intruder_at(level.position_m + from_spherical(3000.0, 111.0 * kDeg, 0.0));
  Track t = model.step(s, level, outside, rng, 0.0, kDt);
  EXPECT_FALSE(t.in_field_of_regard);
  EXPECT_EQ(t.status, TrackStatus::no_track);
  EXPECT_NEAR(s.measurement.azimuth_rad, 111.0 * kDeg, 1e-12);

  const SurveillanceModel noisy(SurveillanceParams::noisy(1.0));
  SurveillanceModel::State sn = noisy.initial_state();
  t = noisy.step(sn, level, outside, rng, 0.0, kDt);
  EXPECT_TRUE(t.in_field_of_regard);
  EXPECT_EQ(t.status, TrackStatus::new_track);
}

// Head-on approach from 6 NM at 100 m/s closing: detected when the range
// drops to 5 NM (t = 18.52 s); the window (18, 19] s is only 50% valid, so the
// track is New at 20 s (first full valid window) and Updated at 21 s.
TEST_F(ForGating, HeadOnApproachIsAcquiredAtTheRangeLimit) {
  const SurveillanceModel realistic(SurveillanceParams::realistic(1.0));
  RandomStream rng(3, 0, streams::surveillance);
  SurveillanceModel::State s = realistic.initial_state();
  const Vec3 v(-100.0, 0.0, 0.0);
  for (int k = 0; k <= 250; ++k) {
    const double t = k * kDt;
    const IntruderTruth i = intruder_at(level.position_m + Vec3(6.0 * units::nm, 0.0, -50.0) + v * t, v);
    const Track tr = realistic.step(s, level, i, rng, t, kDt);
    const bool inside = s.measurement.range_m <= 5.0 * units::nm;
    ASSERT_EQ(tr.in_field_of_regard, inside) << k;
    ASSERT_EQ(inside, t > 18.52 + 1e-9) << k;
    const TrackStatus expected = t < 20.0 - 1e-9   ? TrackStatus::no_track
                                 : t < 21.0 - 1e-9 ? TrackStatus::new_track
                                                   : TrackStatus::updated_track;
    ASSERT_EQ(tr.status, expected) << k;
  }
}

// ---------------------------------------------------------------- ideal

TEST(SurveillanceIdeal, ReturnsExactTruthAndDrawsNothing) {
  const SurveillanceModel model(SurveillanceParams::ideal());
  RandomStream rng(7, 3, streams::surveillance), fresh(7, 3, streams::surveillance);
  RandomStream geometry(11, 0, "test-geometry");
  SurveillanceModel::State s = model.initial_state();
  for (int k = 0; k < 200; ++k) {
    const HostNavigation h = host_at(Vec3(geometry.uniform(-1e4, 1e4), 0.0, -3000.0), geometry.uniform(-1.0, 1.0),
                                     0.1, geometry.uniform(-3.0, 3.0));
    // Anywhere, even far outside the FOR limits.
    const IntruderTruth i = intruder_at(Vec3(geometry.uniform(-5e4, 5e4), geometry.uniform(-5e4, 5e4), -2500.0),
                                        Vec3(geometry.uniform(-100, 100), geometry.uniform(-100, 100), 3.0));
    const Track t = model.step(s, h, i, rng, k * kDt, kDt);
    EXPECT_EQ(t.status, TrackStatus::updated_track);
    EXPECT_TRUE(t.in_field_of_regard);
    EXPECT_EQ(t.position_m, i.position_m);
    EXPECT_EQ(t.velocity_mps, i.velocity_mps);
  }
  EXPECT_EQ(rng.next_u64(), fresh.next_u64());
}

// ---------------------------------------------------------------- state machine

// Scripted drop-outs: the host turns its tail to the intruder to lose it.
struct Script {
  std::function<bool(int)> visible;
  Vec3 intruder_p0 = Vec3(2000.0, 0.0, 0.0);
  Vec3 intruder_v = Vec3(10.0, 20.0, -1.0);
};

std::vector<Track> run_script(const SurveillanceModel& model, const Script& script, int steps,
                              std::vector<IntruderTruth>* truth = nullptr, std::uint64_t seed = 5) {
  RandomStream rng(seed, 0, streams::surveillance);
  SurveillanceModel::State s = model.initial_state();
  std::vector<Track> out;
  for (int k = 0; k < steps; ++k) {
    const double t = k * kDt;
    const HostNavigation h = host_at(Vec3::Zero(), 0.0, 0.0, script.visible(k) ? 0.0 : M_PI);
    const IntruderTruth i = intruder_at(script.intruder_p0 + script.intruder_v * t, script.intruder_v);
    out.push_back(model.step(s, h, i, rng, t, kDt));
    if (truth) truth->push_back(i);
  }
  return out;
}

TEST(SurveillanceStateMachine, WalksThroughAllStatesWithScriptedDropouts) {
  const Script script{[](int k) {
    if (k <= 9) return false;
    if (k <= 38) return true;
    if (k <= 40) return false;  // 8 of 10 valid in (3, 4] s: exactly 80% -> still valid
    if (k <= 47) return true;
    if (k <= 50) return false;  // 7 of 10 in (4, 5] s -> invalid
    if (k <= 60) return true;
    return false;               // lost from 6.1 s on
  }};
  using TS = TrackStatus;
  // Status after the tracker update at t = 0, 1, ..., 13 s.
  const TS expected[14] = {TS::no_track,        TS::no_track,        TS::new_track,       TS::updated_track,
                           TS::updated_track,   TS::predicted_track, TS::updated_track,   TS::predicted_track,
                           TS::predicted_track, TS::predicted_track, TS::predicted_track, TS::predicted_track,
                           TS::no_track,        TS::no_track};
  for (const SurveillanceParams& params : {SurveillanceParams::limited_for(), SurveillanceParams::realistic(1.0)}) {
    const SurveillanceModel model(params);
    std::vector<IntruderTruth> truth;
    const std::vector<Track> tracks = run_script(model, script, 140, &truth);
    for (int k = 0; k < 140; ++k) {
      ASSERT_EQ(tracks[k].status, expected[k / 10]) << "step " << k << " noise " << params.noise_enabled;
      EXPECT_EQ(tracks[k].in_field_of_regard, script.visible(k)) << k;
      if (tracks[k].status == TS::no_track) {
        EXPECT_EQ(tracks[k].position_m, Vec3::Zero());
        EXPECT_EQ(tracks[k].velocity_mps, Vec3::Zero());
      } else if (!params.noise_enabled) {
        // Limited FOR: the truth inside the FOR (exactly), constant-velocity
        // propagation of the last valid measurement outside (exact here too,
        // since the intruder flies at constant velocity).
        if (script.visible(k)) {
          EXPECT_EQ(tracks[k].position_m, truth[k].position_m) << k;
        } else {
          EXPECT_NEAR((tracks[k].position_m - truth[k].position_m).norm(), 0.0, 1e-9) << k;
        }
        EXPECT_EQ(tracks[k].velocity_mps, truth[k].velocity_mps) << k;
      }
    }
  }
}

TEST(SurveillanceStateMachine, UnconfirmedNewTrackIsDroppedAndReinitialised) {
  const Script script{[](int k) { return k == 0 || k >= 25; }};
  const SurveillanceModel model(SurveillanceParams::realistic(1.0));
  const std::vector<Track> tracks = run_script(model, script, 45);
  EXPECT_EQ(tracks[0].status, TrackStatus::new_track);
  EXPECT_EQ(tracks[9].status, TrackStatus::new_track);
  EXPECT_EQ(tracks[10].status, TrackStatus::no_track);  // (0, 1] s all invalid
  EXPECT_EQ(tracks[20].status, TrackStatus::no_track);
  EXPECT_EQ(tracks[30].status, TrackStatus::no_track);  // 6 of 10 valid in (2, 3] s
  EXPECT_EQ(tracks[40].status, TrackStatus::new_track);
  // The new track starts from a fresh measurement near the truth, not from the old filter.
  const Vec3 truth40 = Vec3(2000.0, 0.0, 0.0) + Vec3(10.0, 20.0, -1.0) * 4.0;
  EXPECT_LT((tracks[40].position_m - truth40).norm(), 6.0 * 1.5 * 50.0 * units::ft);
  EXPECT_EQ(tracks[40].velocity_mps.norm() > 0.0, true);
}

TEST(SurveillanceStateMachine, DropTimeIsAParameter) {
  SurveillanceParams p = SurveillanceParams::limited_for();
  p.max_predicted_time_s = 2.0;
  const Script script{[](int k) { return k <= 20; }};
  const std::vector<Track> tracks = run_script(SurveillanceModel(p), script, 60);
  EXPECT_EQ(tracks[20].status, TrackStatus::updated_track);
  EXPECT_EQ(tracks[30].status, TrackStatus::predicted_track);
  EXPECT_EQ(tracks[49].status, TrackStatus::predicted_track);
  EXPECT_EQ(tracks[50].status, TrackStatus::no_track);
}

TEST(SurveillanceStateMachine, UncertaintyLevelMapping) {
  const SurveillanceModel model(SurveillanceParams::realistic(1.0));
  EXPECT_EQ(model.uncertainty_level(TrackStatus::no_track), 0.0);
  EXPECT_EQ(model.uncertainty_level(TrackStatus::new_track), 1.5);
  EXPECT_EQ(model.uncertainty_level(TrackStatus::updated_track), 1.0);
  EXPECT_EQ(model.uncertainty_level(TrackStatus::predicted_track), 2.0);
}

// ---------------------------------------------------------------- measurement noise

double sample_std(const std::vector<double>& x) {
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double ss = 0.0;
  for (double v : x) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(x.size() - 1));
}

TEST(SurveillanceNoise, MeasurementErrorScalesWithKappaAndUl) {
  const double sigma_p = 50.0 * units::ft, sigma_v = 10.0 * units::ft_per_s;
  for (double kappa : {1.0, 3.0}) {
    for (double ul : {1.0, 1.5, 2.0}) {
      const SurveillanceParams p = SurveillanceParams::noisy(kappa);
      RandomStream rng(42, 0, streams::surveillance);
      std::vector<std::vector<double>> samples(6);
      for (int n = 0; n < 20000; ++n) {
        Vec6 xi;
        for (int i = 0; i < 6; ++i) xi[i] = rng.normal();
        const Vec6 e = scaled_measurement_error(p, ul, xi);
        for (int i = 0; i < 6; ++i) samples[i].push_back(e[i]);
      }
      for (int i = 0; i < 6; ++i) {
        const double expected = kappa * ul * (i < 3 ? sigma_p : sigma_v);
        EXPECT_NEAR(sample_std(samples[i]) / expected, 1.0, 0.03) << kappa << " " << ul << " " << i;
      }
    }
  }
  EXPECT_EQ(scaled_measurement_error(SurveillanceParams::noisy(0.0), 2.0, Vec6::Ones()), Vec6::Zero());
}

// With alpha = 1, beta = gamma = 0 the filter passes the measurement through
// ("gains of unity ... no filtering"), so the track shows the measurement error.
TEST(SurveillanceNoise, TrackErrorWithoutFilteringFollowsStatusUl) {
  for (double kappa : {0.5, 2.0}) {
    for (bool stay_new : {false, true}) {
      SurveillanceParams p = SurveillanceParams::noisy(kappa);
      p.alpha = 1.0;
      p.beta = 0.0;
      p.gamma = 0.0;
      if (stay_new) p.tracker_update_interval_s = 1e6;  // the track never leaves New (UL 1.5)
      const SurveillanceModel model(p);
      RandomStream rng(9, 1, streams::surveillance);
      SurveillanceModel::State s = model.initial_state();
      std::vector<std::vector<double>> err(6);
      const Vec3 v(-80.0, 30.0, 2.0);
      for (int k = 0; k < 6000; ++k) {
        const double t = k * kDt;
        const IntruderTruth i = intruder_at(Vec3(1000.0, 0.0, -3000.0) + v * t, v);
        const Track tr = model.step(s, HostNavigation{}, i, rng, t, kDt);
        if (k < 10) continue;
        ASSERT_EQ(tr.status, stay_new ? TrackStatus::new_track : TrackStatus::updated_track);
        for (int a = 0; a < 3; ++a) {
          err[a].push_back(tr.position_m[a] - i.position_m[a]);
          err[3 + a].push_back(tr.velocity_mps[a] - i.velocity_mps[a]);
        }
      }
      const double ul = stay_new ? 1.5 : 1.0;
      for (int a = 0; a < 6; ++a) {
        const double expected = kappa * ul * (a < 3 ? 50.0 * units::ft : 10.0 * units::ft_per_s);
        EXPECT_NEAR(sample_std(err[a]) / expected, 1.0, 0.05) << kappa << " " << stay_new << " " << a;
      }
    }
  }
}

// A Predicted track that has a valid sample in the current step is corrected
// with UL_predicted noise; Updated steps use UL_updated. Common random numbers
// make the comparison exact: doubling UL_predicted doubles the error exactly
// where the status is Predicted and changes nothing before.
TEST(SurveillanceNoise, PredictedTrackMeasurementsUsePredictedUl) {
  const Script script{[](int k) { return k <= 23 || k >= 27; }};  // 7 of 10 valid in (2, 3] s
  auto run = [&](double ul_predicted) {
    SurveillanceParams p = SurveillanceParams::realistic(1.0);
    p.alpha = 1.0;  // pass-through: the track is the measurement
    p.beta = 0.0;
    p.gamma = 0.0;
    p.ul_predicted_track = ul_predicted;
    std::vector<IntruderTruth> truth;
    std::vector<Track> tracks = run_script(SurveillanceModel(p), script, 45, &truth, 31);
    std::vector<Vec3> err;
    for (std::size_t k = 0; k < tracks.size(); ++k) err.push_back(tracks[k].position_m - truth[k].position_m);
    return std::make_pair(tracks, err);
  };
  const auto [tracks2, err2] = run(2.0);
  const auto [tracks4, err4] = run(4.0);
  for (int k = 0; k < 45; ++k) {
    ASSERT_EQ(tracks2[k].status, tracks4[k].status);
    const TrackStatus expected = k < 10   ? TrackStatus::new_track
                                 : k < 30 ? TrackStatus::updated_track
                                 : k < 40 ? TrackStatus::predicted_track
                                          : TrackStatus::updated_track;
    ASSERT_EQ(tracks2[k].status, expected) << k;
    if (expected == TrackStatus::predicted_track) {
      EXPECT_GT(err2[k].norm(), 0.0);
      EXPECT_NEAR((err4[k] - 2.0 * err2[k]).norm(), 0.0, 1e-9) << k;
    } else if (k < 30) {
      EXPECT_EQ(err4[k], err2[k]) << k;
    }
  }
}

// ---------------------------------------------------------------- filter

// Steady-state error variance ratio of one alpha-beta-gamma channel: the error
// obeys e(k) = (I - K H) F e(k-1) + K n(k) for a constant-acceleration target,
// so its covariance solves P = A P A' + K K' (unit measurement variance).
double steady_state_std_ratio(double alpha, double beta, double gamma, double dt) {
  Eigen::Matrix3d F;
  F << 1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0;
  const Eigen::Vector3d K(alpha, beta / dt, gamma / (dt * dt));
  Eigen::RowVector3d H(1.0, 0.0, 0.0);
  const Eigen::Matrix3d A = (Eigen::Matrix3d::Identity() - K * H) * F;
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 20000; ++i) P = A * P * A.transpose() + K * K.transpose();
  return std::sqrt(P(0, 0));
}

struct ErrorStats {
  std::vector<double> pos, vel;  // pooled over the three axes
};

// Runs a noisy (FOR off) tracker on a target with p(t) = p0 + v0 t + a t^2 / 2.
ErrorStats run_target(const SurveillanceParams& p, const Vec3& v0, const Vec3& a, double t_from, double t_to,
                      std::uint64_t seed, std::vector<Track>* tracks = nullptr) {
  const SurveillanceModel model(p);
  RandomStream rng(seed, 0, streams::surveillance);
  SurveillanceModel::State s = model.initial_state();
  ErrorStats st;
  const Vec3 p0(3000.0, -2000.0, -3000.0);
  const int n = static_cast<int>(std::lround(t_to / kDt));
  for (int k = 0; k <= n; ++k) {
    const double t = k * kDt;
    const IntruderTruth i = intruder_at(p0 + v0 * t + 0.5 * a * t * t, v0 + a * t);
    const Track tr = model.step(s, HostNavigation{}, i, rng, t, kDt);
    if (tracks) tracks->push_back(tr);
    if (t < t_from - 1e-9) continue;
    for (int ax = 0; ax < 3; ++ax) {
      st.pos.push_back(tr.position_m[ax] - i.position_m[ax]);
      st.vel.push_back(tr.velocity_mps[ax] - i.velocity_mps[ax]);
    }
  }
  return st;
}

double rms(const std::vector<double>& x) {
  double ss = 0.0;
  for (double v : x) ss += v * v;
  return std::sqrt(ss / static_cast<double>(x.size()));
}
double mean(const std::vector<double>& x) {
  double m = 0.0;
  for (double v : x) m += v;
  return m / static_cast<double>(x.size());
}

TEST(SurveillanceFilter, ConstantVelocityTargetConvergesToTheoreticalNoiseFloor) {
  const SurveillanceParams p = SurveillanceParams::noisy(1.0);
  const Vec3 v(120.0, -60.0, 5.0);
  const double ratio = steady_state_std_ratio(p.alpha, p.beta, p.gamma, kDt);
  ASSERT_GT(ratio, 0.3);
  ASSERT_LT(ratio, 1.0);  // the filter reduces the noise
  // Steady state (Updated, UL 1): sample std matches sqrt(P00) sigma.
  const ErrorStats late = run_target(p, v, Vec3::Zero(), 20.0, 1000.0, 21);
  EXPECT_NEAR(sample_std(late.pos) / (ratio * 50.0 * units::ft), 1.0, 0.12);
  EXPECT_NEAR(sample_std(late.vel) / (ratio * 10.0 * units::ft_per_s), 1.0, 0.12);
  EXPECT_LT(std::fabs(mean(late.pos)), 0.1 * 50.0 * units::ft);  // no lag bias
  EXPECT_LT(std::fabs(mean(late.vel)), 0.1 * 10.0 * units::ft_per_s);
  // The error shrinks: the first second (zero initial rate, eq. 3.5.15b) is
  // dominated by the lag, far above the noise floor; seconds 2-5 are close to it.
  const ErrorStats first = run_target(p, v, Vec3::Zero(), 0.0, 1.0, 21);
  const ErrorStats settling = run_target(p, v, Vec3::Zero(), 2.0, 5.0, 21);
  EXPECT_GT(rms(first.pos), 2.0 * rms(late.pos));
  EXPECT_LT(rms(settling.pos), 1.5 * rms(late.pos));
  EXPECT_LT(rms(settling.pos), rms(first.pos));
}

TEST(SurveillanceFilter, ConstantAccelerationTargetIsTrackedWithoutBias) {
  const Vec3 v(100.0, 20.0, -3.0), a(2.0, -3.0, 0.5);
  // Exact measurements (noise switch on, kappa 0): the filter's own dynamics.
  const SurveillanceParams exact = SurveillanceParams::noisy(0.0);
  const ErrorStats early = run_target(exact, v, a, 0.5, 0.5, 3);
  const ErrorStats late = run_target(exact, v, a, 30.0, 30.0, 3);
  EXPECT_GT(rms(early.pos), 1.0);      // initial lag
  EXPECT_LT(rms(late.pos), 1e-3);      // converged: alpha-beta-gamma is unbiased for constant acceleration
  EXPECT_LT(rms(late.vel), 1e-3);
  // With noise: no bias, the same noise floor as for constant velocity.
  const SurveillanceParams p = SurveillanceParams::noisy(1.0);
  const double ratio = steady_state_std_ratio(p.alpha, p.beta, p.gamma, kDt);
  const ErrorStats noisy = run_target(p, v, a, 20.0, 600.0, 4);
  EXPECT_LT(std::fabs(mean(noisy.pos)), 0.1 * 50.0 * units::ft);
  EXPECT_NEAR(sample_std(noisy.pos) / (ratio * 50.0 * units::ft), 1.0, 0.15);
}

TEST(SurveillanceFilter, ErrorIsLinearInKappaWithCommonRandomNumbers) {
  const Vec3 v(-90.0, 40.0, 1.0), a(0.0, 1.0, 0.0);
  std::vector<Track> t0, t1, t3;
  run_target(SurveillanceParams::noisy(0.0), v, a, 0.0, 30.0, 77, &t0);
  run_target(SurveillanceParams::noisy(1.0), v, a, 0.0, 30.0, 77, &t1);
  run_target(SurveillanceParams::noisy(3.0), v, a, 0.0, 30.0, 77, &t3);
  ASSERT_EQ(t0.size(), t3.size());
  double max_dev = 0.0, max_signal = 0.0;
  for (std::size_t k = 0; k < t0.size(); ++k) {
    const Vec3 d1 = t1[k].position_m - t0[k].position_m, d3 = t3[k].position_m - t0[k].position_m;
    max_dev = std::fmax(max_dev, (d3 - 3.0 * d1).norm());
    max_signal = std::fmax(max_signal, d1.norm());
  }
  EXPECT_GT(max_signal, 1.0);
  EXPECT_LT(max_dev, 1e-6);
}

TEST(SurveillanceFilter, TrackerRateFilterPredictsBetweenUpdates) {
  SurveillanceParams p = SurveillanceParams::noisy(0.0);
  p.filter_rate = FilterRate::every_tracker_update;
  const Vec3 v(100.0, 50.0, 0.0), a(0.5, 0.0, 0.0);
  // Converges more slowly (Delta t = 1 s) but to the truth, also between updates.
  const ErrorStats late = run_target(p, v, a, 150.0, 160.0, 1);
  EXPECT_LT(rms(late.pos), 1e-2);
  // With noise the filter state changes only at tracker updates.
  p.noise_level = 1.0;
  const SurveillanceModel model(p);
  RandomStream rng(2, 0, streams::surveillance);
  SurveillanceModel::State s = model.initial_state();
  for (int k = 0; k < 55; ++k) {
    const double t = k * kDt;
    model.step(s, HostNavigation{}, intruder_at(v * t, v), rng, t, kDt);
    EXPECT_NEAR(s.filter_time_s, std::floor(t + 1e-9), 1e-9) << k;
  }
}

// Issue 27 item 11: a coasting track (no valid measurement) is the filter's
// prediction, eq. 3.5.17, channel by channel: the position extrapolated with
// the position channels' own rate and acceleration estimates, the velocity
// with the velocity channels'. With Delta t = 0.1 s these estimates are
// noisy (at kappa 2 about 43 m/s and 43 m/s^2 one sigma per axis), so the
// coasting position runs away from the truth and from its own velocity: the
// thesis as printed (docs/assumptions/surveillance.md), pinned here.
TEST(SurveillanceFilter, CoastingIsEquation3517PerChannelNotTheVelocityChannel) {
  const SurveillanceModel model(SurveillanceParams::realistic(2.0));
  RandomStream rng(878, 0, streams::surveillance);
  SurveillanceModel::State s = model.initial_state();
  const Vec3 v(0.0, 90.0, 0.0);  // crossing ahead, as in the encounter
  SurveillanceModel::State last_valid;
  double last_valid_t = 0.0, largest_gap = 0.0;
  for (int k = 0; k <= 250; ++k) {
    const double t = k * kDt;
    const bool visible = k < 200;  // seen for 20 s, then the host turns its tail to it
    const HostNavigation h = host_at(Vec3::Zero(), 0.0, 0.0, visible ? 0.0 : M_PI);
    const Track tr = model.step(s, h, intruder_at(Vec3(3000.0, -1000.0, 0.0) + v * t, v), rng, t, kDt);
    if (visible) {
      last_valid = s;
      last_valid_t = t;
      continue;
    }
    ASSERT_FALSE(tr.in_field_of_regard);
    if (tr.status == TrackStatus::no_track) break;
    // eq. 3.5.17 from the last corrected state, in closed form.
    const double tau = t - last_valid_t;
    const Vec6 z = last_valid.z + last_valid.z_rate * tau + 0.5 * tau * tau * last_valid.z_accel;
    EXPECT_NEAR((tr.position_m - z.head<3>()).norm(), 0.0, 1e-6) << t;
    EXPECT_NEAR((tr.velocity_mps - z.tail<3>()).norm(), 0.0, 1e-6) << t;
    largest_gap = std::fmax(largest_gap, (last_valid.z_rate.head<3>() - last_valid.z.tail<3>()).norm());
  }
  // The position channels' rate is not the velocity channels' estimate.
  EXPECT_GT(largest_gap, 1.0);
}

// ---------------------------------------------------------------- reproducibility

TEST(SurveillanceReproducibility, IdenticalSeedsGiveIdenticalTracks) {
  const Script script{[](int k) { return (k / 7) % 5 != 0; }};
  const SurveillanceModel model(SurveillanceParams::realistic(2.0));
  const std::vector<Track> a = run_script(model, script, 300, nullptr, 123);
  const std::vector<Track> b = run_script(model, script, 300, nullptr, 123);
  const std::vector<Track> c = run_script(model, script, 300, nullptr, 124);
  bool any_difference = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].status, b[k].status);
    EXPECT_EQ(a[k].position_m, b[k].position_m);
    EXPECT_EQ(a[k].velocity_mps, b[k].velocity_mps);
    if (a[k].position_m != c[k].position_m) any_difference = true;
  }
  EXPECT_TRUE(any_difference);
}

// ---------------------------------------------------------------- parameters

TEST(SurveillanceParamsTest, PresetsMatchTable43) {
  EXPECT_TRUE(SurveillanceParams{}.validate().empty());
  const auto ideal = SurveillanceParams::ideal();
  EXPECT_FALSE(ideal.field_of_regard_enabled);
  EXPECT_FALSE(ideal.noise_enabled);
  const auto noisy = SurveillanceParams::noisy(3.0);
  EXPECT_FALSE(noisy.field_of_regard_enabled);
  EXPECT_TRUE(noisy.noise_enabled);
  EXPECT_EQ(noisy.noise_level, 3.0);
  const auto lim = SurveillanceParams::limited_for();
  EXPECT_TRUE(lim.field_of_regard_enabled);
  EXPECT_FALSE(lim.noise_enabled);
  const auto real = SurveillanceParams::realistic(5.0);
  EXPECT_TRUE(real.field_of_regard_enabled);
  EXPECT_TRUE(real.noise_enabled);
  EXPECT_EQ(real.noise_level, 5.0);
  for (const auto& p : {ideal, noisy, lim, real}) {
    EXPECT_TRUE(p.validate().empty());
    EXPECT_DOUBLE_EQ(p.for_range_m, 9260.0);
    EXPECT_DOUBLE_EQ(p.for_azimuth_rad, 110.0 * kDeg);
    EXPECT_DOUBLE_EQ(p.for_elevation_rad, 15.0 * kDeg);
    EXPECT_DOUBLE_EQ(p.sigma_east_m, 15.24);
    EXPECT_NEAR(p.sigma_down_mps, 3.048, 1e-12);
    EXPECT_EQ(p.alpha, 0.4);
    EXPECT_EQ(p.beta, 0.1);
    EXPECT_EQ(p.gamma, 0.01);
  }
}

TEST(SurveillanceParamsTest, ValidateNamesTheOffendingField) {
  auto expect_error = [](SurveillanceParams p, const char* field) {
    const auto errors = p.validate();
    ASSERT_FALSE(errors.empty()) << field;  // alpha = 0 also breaks the gamma bound
    EXPECT_NE(errors[0].find(field), std::string::npos) << errors[0];
    EXPECT_NE(errors[0].find("allowed"), std::string::npos) << errors[0];
    EXPECT_THROW(SurveillanceModel{p}, std::invalid_argument);
  };
  SurveillanceParams p;
  p.noise_level = -1.0;
  expect_error(p, "noise_level");
  p = {};
  p.for_range_m = 0.0;
  expect_error(p, "for_range_nm");
  p = {};
  p.for_azimuth_rad = 4.0;
  expect_error(p, "for_azimuth_deg");
  p = {};
  p.for_elevation_rad = -0.1;
  expect_error(p, "for_elevation_deg");
  p = {};
  p.sigma_down_mps = -1.0;
  expect_error(p, "sigma_down_ft_s");
  p = {};
  p.ul_predicted_track = -2.0;
  expect_error(p, "ul_predicted_track");
  p = {};
  p.tracker_update_interval_s = 0.0;
  expect_error(p, "tracker_update_interval_s");
  p = {};
  p.valid_measurement_fraction = 1.2;
  expect_error(p, "valid_measurement_fraction");
  p = {};
  p.max_predicted_time_s = -1.0;
  expect_error(p, "max_predicted_time_s");
  p = {};
  p.alpha = 0.0;
  expect_error(p, "alpha");
  p = {};
  p.beta = 3.5;
  expect_error(p, "beta");
  p = {};
  p.gamma = 0.2;  // > 4 alpha beta / (2 - alpha) = 0.1: unstable
  expect_error(p, "gamma");
}

}  // namespace
}  // namespace cafarm
