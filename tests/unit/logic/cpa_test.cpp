// Unit tests of the linear CPA and the alert test (thesis §3.6.1, eq. 3.6.4-3.6.11),
// against hand-computed geometries.
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.hpp"
#include "logic/cpa.hpp"

namespace cafarm {
namespace {

TEST(Cpa, HeadOnMeetsInTenSeconds) {
  // Host at the origin flying north at 100 m/s, intruder 2000 m north flying south at 100 m/s.
  const CpaGeometry g = cpa_geometry(Vec3(0, 0, 0), Vec3(100, 0, 0), Vec3(2000, 0, 0), Vec3(-100, 0, 0));
  EXPECT_DOUBLE_EQ(g.range_m, 2000.0);
  EXPECT_DOUBLE_EQ(g.range_rate_mps, -200.0);  // converging
  EXPECT_DOUBLE_EQ(g.time_to_cpa_s, 10.0);     // 2000 * 200 / 200^2
  EXPECT_NEAR(g.miss_distance_m, 0.0, 1e-12);
}

TEST(Cpa, HeadOnWithLateralAndVerticalOffset) {
  // r = (2000, 100, -30) (intruder 100 m east, 30 m above), V_AB = (200, 0, 0).
  const Vec3 r(2000, 100, -30), v_ab(200, 0, 0);
  EXPECT_DOUBLE_EQ(time_to_cpa_s(r, v_ab), 10.0);
  const Vec3 d = miss_vector_m(r, v_ab);  // 10 * V_AB - r = (0, -100, 30): A is west of and below B
  EXPECT_NEAR(d.x(), 0.0, 1e-12);
  EXPECT_NEAR(d.y(), -100.0, 1e-12);
  EXPECT_NEAR(d.z(), 30.0, 1e-12);
  EXPECT_NEAR(miss_distance_m(r, v_ab), std::sqrt(100.0 * 100.0 + 30.0 * 30.0), 1e-9);
  const CpaGeometry g = cpa_geometry(r, v_ab);
  EXPECT_NEAR(g.horizontal_miss_m, 100.0, 1e-9);
  EXPECT_NEAR(g.vertical_miss_m, 30.0, 1e-9);
  EXPECT_NEAR(g.horizontal_range_m, std::hypot(2000.0, 100.0), 1e-9);
  EXPECT_DOUBLE_EQ(g.vertical_range_m, 30.0);
  EXPECT_NEAR(g.range_m, std::sqrt(2000.0 * 2000.0 + 100.0 * 100.0 + 30.0 * 30.0), 1e-9);
  // Range rate eq. 3.6.4: -(V_AB . r)/|r|.
  EXPECT_NEAR(g.range_rate_mps, -200.0 * 2000.0 / g.range_m, 1e-9);
}

TEST(Cpa, RightAngleCrossing) {
  // Host north at 100 m/s from the origin; intruder east at 100 m/s from (1000, -1200):
  // r = (1000, -1200, 0), V_AB = (100, -100, 0): t = 2.2e5 / 2e4 = 11 s,
  // d = 11 V_AB - r = (100, 100, 0).
  const CpaGeometry g = cpa_geometry(Vec3(0, 0, 0), Vec3(100, 0, 0), Vec3(1000, -1200, 0), Vec3(0, 100, 0));
  EXPECT_NEAR(g.time_to_cpa_s, 11.0, 1e-12);
  EXPECT_NEAR(g.miss_vector_m.x(), 100.0, 1e-9);
  EXPECT_NEAR(g.miss_vector_m.y(), 100.0, 1e-9);
  EXPECT_NEAR(g.miss_distance_m, 100.0 * std::sqrt(2.0), 1e-9);
  // The miss vector is perpendicular to the relative velocity.
  EXPECT_NEAR(g.miss_vector_m.dot(Vec3(100, -100, 0)), 0.0, 1e-6);
  // Exact collision course from (1000, -1000).
  const CpaGeometry hit = cpa_geometry(Vec3(0, 0, 0), Vec3(100, 0, 0), Vec3(1000, -1000, 0), Vec3(0, 100, 0));
  EXPECT_NEAR(hit.time_to_cpa_s, 10.0, 1e-12);
  EXPECT_NEAR(hit.miss_distance_m, 0.0, 1e-9);
}

TEST(Cpa, DivergingHasNegativeTimeAndPositiveRangeRate) {
  // Intruder 2000 m behind, flying north at 50 m/s, host at 100 m/s: opening at 50 m/s.
  const CpaGeometry g = cpa_geometry(Vec3(0, 0, 0), Vec3(100, 0, 0), Vec3(-2000, 0, 0), Vec3(50, 0, 0));
  EXPECT_DOUBLE_EQ(g.time_to_cpa_s, -40.0);
  EXPECT_DOUBLE_EQ(g.range_rate_mps, 50.0);
  EXPECT_FALSE(alert_condition(g, ConflictDetectionParams{}));
}

TEST(Cpa, ParallelSameVelocityKeepsSeparation) {
  const CpaGeometry g = cpa_geometry(Vec3(0, 0, 0), Vec3(100, 5, -2), Vec3(300, 400, 0), Vec3(100, 5, -2));
  EXPECT_DOUBLE_EQ(g.time_to_cpa_s, 0.0);
  EXPECT_DOUBLE_EQ(g.range_rate_mps, 0.0);
  EXPECT_DOUBLE_EQ(g.miss_distance_m, 500.0);  // the separation never changes
  ConflictDetectionParams p;
  p.distance_threshold_m = 1000.0;
  EXPECT_FALSE(alert_condition(g, p));  // 0 < t fails: no alert for a constant separation
}

TEST(Cpa, CoLocated) {
  const CpaGeometry g = cpa_geometry(Vec3(10, 20, -30), Vec3(100, 0, 0), Vec3(10, 20, -30), Vec3(-50, 0, 0));
  EXPECT_DOUBLE_EQ(g.range_m, 0.0);
  EXPECT_DOUBLE_EQ(g.range_rate_mps, 0.0);
  EXPECT_DOUBLE_EQ(g.time_to_cpa_s, 0.0);
  EXPECT_DOUBLE_EQ(g.miss_distance_m, 0.0);
  EXPECT_FALSE(alert_condition(g, ConflictDetectionParams{}));  // the CPA is now, not ahead
}

TEST(Cpa, AlertConditionThresholds) {
  ConflictDetectionParams p;  // CAS-30-500
  p.time_threshold_s = 30.0;
  p.distance_threshold_m = 500.0 * units::ft;
  // Head on, miss 100 ft, 25 s to go: alert.
  const double closing = 200.0;
  auto head_on = [&](double t_s, double miss_m) {
    return cpa_geometry(Vec3(closing * t_s, miss_m, 0), Vec3(closing, 0, 0));
  };
  EXPECT_TRUE(conflict_detected(head_on(25.0, 100.0 * units::ft), p));
  EXPECT_TRUE(conflict_detected(head_on(30.0, 100.0 * units::ft), p));   // t = t_TH included
  EXPECT_FALSE(conflict_detected(head_on(30.5, 100.0 * units::ft), p));  // too early
  EXPECT_TRUE(conflict_detected(head_on(10.0, 499.0 * units::ft), p));
  EXPECT_FALSE(conflict_detected(head_on(10.0, 501.0 * units::ft), p));  // misses by more than R_TH
  // CAS-15-6560 alerts on the wide miss but not on the early one.
  ConflictDetectionParams wide = p;
  wide.time_threshold_s = 15.0;
  wide.distance_threshold_m = 6560.0 * units::ft;
  EXPECT_TRUE(conflict_detected(head_on(10.0, 6000.0 * units::ft), wide));
  EXPECT_FALSE(conflict_detected(head_on(25.0, 100.0 * units::ft), wide));
}

TEST(Cpa, TriggerZone) {
  ConflictDetectionParams p;
  p.time_threshold_s = 60.0;
  p.trigger_range_m = 5000.0;
  p.trigger_altitude_m = 300.0;
  // Collision course 50 s away at 200 m/s closing: 10 km, outside the 5 km zone.
  const CpaGeometry far = cpa_geometry(Vec3(10000, 0, 0), Vec3(200, 0, 0));
  EXPECT_TRUE(alert_condition(far, p));
  EXPECT_FALSE(in_trigger_zone(far, p));
  EXPECT_FALSE(conflict_detected(far, p));
  const CpaGeometry near = cpa_geometry(Vec3(4000, 0, 0), Vec3(200, 0, 0));
  EXPECT_TRUE(conflict_detected(near, p));
  // 400 m above now, closing vertically too (collision course): outside dh_TH.
  const CpaGeometry above = cpa_geometry(Vec3(4000, 0, -400), Vec3(200, 0, -20));
  EXPECT_NEAR(above.miss_distance_m, 0.0, 1e-9);
  EXPECT_FALSE(in_trigger_zone(above, p));
  EXPECT_FALSE(conflict_detected(above, p));
}

TEST(Cpa, DetectionParamsValidate) {
  EXPECT_TRUE(ConflictDetectionParams{}.validate().empty());
  ConflictDetectionParams p;
  p.time_threshold_s = 0.0;
  p.trigger_range_m = -1.0;
  const auto errors = p.validate("detection.");
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("detection.time_threshold_s"), std::string::npos);
  EXPECT_NE(errors[1].find("detection.trigger_range_nm"), std::string::npos);
}

}  // namespace
}  // namespace cafarm
