// Unit tests of the baseline presets, name parsing (Table 4.4) and the logic factory.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "core/units.hpp"
#include "logic/baseline/baseline_logic.hpp"
#include "logic/logic_factory.hpp"

namespace cafarm {
namespace {

std::string error_of(const std::string& name) {
  try {
    (void)make_logic(name);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(BaselineParams, DefaultsAreTheThesisValues) {
  const BaselineParams p;
  EXPECT_TRUE(p.validate().empty());
  EXPECT_DOUBLE_EQ(p.update_rate_hz, 10.0);
  EXPECT_DOUBLE_EQ(p.update_period_s(), 0.1);
  EXPECT_NEAR(p.bubble_radius_m, 609.6, 1e-9);   // R' = 2000 ft
  EXPECT_NEAR(p.clear_range_m, 182.88, 1e-9);    // 600 ft
  EXPECT_NEAR(p.limits.speed_min_mps / units::kt, 151.0, 1e-9);
  EXPECT_NEAR(p.limits.speed_max_mps / units::kt, 233.0, 1e-9);
  EXPECT_NEAR(p.limits.vertical_speed_max_mps / units::ft_per_min, 1968.0, 1e-9);
  EXPECT_NEAR(p.limits.vertical_speed_min_mps / units::ft_per_min, -1968.0, 1e-9);
}

TEST(BaselineParams, CasPresetsOfTable44) {
  for (double t : {15.0, 30.0}) {
    for (double d : {250.0, 500.0, 820.0, 1640.0, 3280.0, 6560.0}) {
      const BaselineParams p = BaselineParams::cas(t, d);
      EXPECT_TRUE(p.validate().empty());
      EXPECT_DOUBLE_EQ(p.detection.time_threshold_s, t);
      EXPECT_DOUBLE_EQ(p.detection.distance_threshold_m, d * units::ft);
      const std::string name = "CAS-" + std::to_string(static_cast<int>(t)) + "-" + std::to_string(static_cast<int>(d));
      EXPECT_EQ(p.name(), name);
      const BaselineParams q = BaselineParams::from_name(name);
      EXPECT_DOUBLE_EQ(q.detection.time_threshold_s, t);
      EXPECT_DOUBLE_EQ(q.detection.distance_threshold_m, d * units::ft);
      EXPECT_DOUBLE_EQ(q.update_rate_hz, 10.0);
    }
  }
}

TEST(BaselineParams, RateSuffixAndBaseValues) {
  BaselineParams base;
  base.clear_confirm_time_s = 3.0;
  const BaselineParams p = BaselineParams::from_name("CAS-30-500@2Hz", base);
  EXPECT_DOUBLE_EQ(p.update_rate_hz, 2.0);
  EXPECT_DOUBLE_EQ(p.update_period_s(), 0.5);
  EXPECT_DOUBLE_EQ(p.clear_confirm_time_s, 3.0);  // from the base
  EXPECT_EQ(p.name(), "CAS-30-500@2Hz");
  EXPECT_DOUBLE_EQ(BaselineParams::from_name("CAS-7.5-250.5").detection.time_threshold_s, 7.5);
  EXPECT_EQ(BaselineParams::from_name("CAS-30-500@10Hz").name(), "CAS-30-500");
}

TEST(BaselineParams, MalformedNamesAreRejectedWithTheForm) {
  for (const char* bad : {"CAS-30", "CAS-30-", "CAS--500", "CAS-30-500ft", "CAS-30-500@2", "CAS-30-500@Hz",
                          "cas-30-500", "CAS-30-500 ", "CAS-x-500", "CAS-30-5e2", "CAS-30--500", "CAS-30-500@2Hz@2Hz"}) {
    EXPECT_THROW(BaselineParams::from_name(bad), std::invalid_argument) << bad;
  }
  try {
    BaselineParams::from_name("CAS-30");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CAS-<time threshold s>-<distance threshold ft>"), std::string::npos);
  }
  // Well formed but out of range: the message names the field.
  try {
    BaselineParams::from_name("CAS-0-500");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("time_threshold_s = 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(BaselineParams::from_name("CAS-30-500@0Hz"), std::invalid_argument);
}

TEST(BaselineParams, ValidateNamesTheField) {
  BaselineParams p;
  p.limits.speed_max_mps = p.limits.speed_min_mps - 1.0;
  p.clear_confirm_time_s = -1.0;
  const auto errors = p.validate();
  ASSERT_EQ(errors.size(), 2u);
  // Ranges of single fields first, then the relations between fields.
  EXPECT_NE(errors[0].find("clear_confirm_time_s = -1: allowed [0, 600] s"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("limits.speed_max_kt"), std::string::npos) << errors[1];
}

TEST(LogicFactory, NoneNeverAlertsAndPassesTheNominal) {
  auto logic = make_logic("none");
  EXPECT_DOUBLE_EQ(logic->update_period_s(), 0.1);
  LogicInput in;
  in.host.velocity_mps = Vec3(100, 0, 0);
  in.track.status = TrackStatus::updated_track;
  in.track.position_m = Vec3(2000, 0, 0);  // a collision course
  in.track.velocity_mps = Vec3(-100, 0, 0);
  in.nominal = ManoeuvreCommand{.ground_speed_mps = 90.0, .track_rad = 0.2, .vertical_speed_mps = -1.0};
  const LogicOutput o = logic->update(in);
  EXPECT_FALSE(o.alert);
  EXPECT_FALSE(o.resolving);
  EXPECT_EQ(o.conflicts_detected, 0);
  EXPECT_TRUE(o.all_cleared);
  EXPECT_EQ(o.command.ground_speed_mps, 90.0);
  EXPECT_EQ(o.command.track_rad, 0.2);
  EXPECT_EQ(o.command.vertical_speed_mps, -1.0);
}

TEST(LogicFactory, BuildsBaselineConfigurations) {
  auto logic = make_logic("CAS-30-500");
  auto* baseline = dynamic_cast<BaselineLogic*>(logic.get());
  ASSERT_NE(baseline, nullptr);
  EXPECT_DOUBLE_EQ(baseline->params().detection.time_threshold_s, 30.0);
  EXPECT_DOUBLE_EQ(logic->update_period_s(), 0.1);
  EXPECT_DOUBLE_EQ(make_logic("CAS-30-500@2Hz")->update_period_s(), 0.5);
  LogicDefaults defaults;
  defaults.baseline.detection.trigger_range_m = 3000.0;
  auto custom = make_logic("CAS-15-820", defaults);
  const auto& cp = dynamic_cast<BaselineLogic&>(*custom).params();
  EXPECT_DOUBLE_EQ(cp.detection.trigger_range_m, 3000.0);
  EXPECT_DOUBLE_EQ(cp.detection.distance_threshold_m, 820.0 * units::ft);
}

TEST(LogicFactory, UnknownNamesListTheAllowedForms) {
  const std::string e = error_of("tcas");
  EXPECT_NE(e.find("\"none\""), std::string::npos) << e;
  EXPECT_NE(e.find("CAS-<time threshold s>-<distance threshold ft>"), std::string::npos) << e;
  EXPECT_NE(error_of("CAS-30").find("CAS-<time threshold s>"), std::string::npos);
  EXPECT_FALSE(error_of("").empty());
  EXPECT_FALSE(error_of("None").empty());
  EXPECT_NO_THROW(validate_logic_name("none"));
  EXPECT_NO_THROW(validate_logic_name("CAS-15-6560@2Hz"));
  EXPECT_THROW(validate_logic_name("CAS-15"), std::invalid_argument);
}

// Issue 27 item 3: a slip in the suffix names every form and the name it is a slip of.
TEST(LogicFactory, MisspeltSuffixNamesEveryFormAndTheNearestName) {
  const std::string e = error_of("CAS-30-500-TXP");
  for (const char* form : {"\"none\"", "@<update rate>Hz", "-TP\"", "-TPX\"", "adds ingredients with +",
                           "removes them with ~", "volume, reactive", "+detect10, +blind, +pathrate, +between"})
    EXPECT_NE(e.find(form), std::string::npos) << form << " in " << e;
  EXPECT_NE(e.find("did you mean \"CAS-30-500-TPX\"?"), std::string::npos) << e;
  EXPECT_NE(error_of("CAS-30-500-PT@2Hz").find("did you mean \"CAS-30-500-TP@2Hz\"?"), std::string::npos);
  EXPECT_THROW(make_logic("CAS-30-500-TXP"), std::invalid_argument);
  const std::string ingredient = error_of("CAS-30-500-TP+volme");
  EXPECT_NE(ingredient.find("allowed volume, reactive, hysteresis, dense, envelope, fallback, accel, detect10, blind, "
                            "pathrate, between"),
            std::string::npos)
      << ingredient;
  EXPECT_NE(ingredient.find("did you mean \"volume\"?"), std::string::npos) << ingredient;
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

// Issue 13: "CAS-" + 100,000 digits + "-500" overflowed the stack inside
// std::regex_match. Every entry point refuses an over-long name before parsing.
TEST(LogicFactory, OverLongNamesAreRefusedBeforeParsingNamingTheLimit) {
  const std::string huge = "CAS-" + std::string(100000, '3') + "-500";
  const std::string huge_tp = "CAS-30-500-TP" + std::string(50000, '+') ;
  for (const std::string& name : {huge, huge_tp, huge + "-TPX"}) {
    for (auto call : {+[](const std::string& n) { validate_logic_name(n); }, +[](const std::string& n) { make_logic(n); },
                      +[](const std::string& n) { BaselineParams::from_name(n); },
                      +[](const std::string& n) { DeliberativeParams::from_name(n); }}) {
      try {
        call(name);
        ADD_FAILURE() << "an over-long name was accepted";
      } catch (const std::invalid_argument& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("allowed at most 128"), std::string::npos) << what.substr(0, 200);
        EXPECT_LT(what.size(), 300u) << "the message must not repeat the whole name";
      }
    }
  }
  EXPECT_NO_THROW(validate_logic_name("CAS-30-500-TPX~volume~reactive~hysteresis~dense~envelope+detect10@2Hz"));
}

}  // namespace
}  // namespace cafarm
