// Unit / functional tests of the deliberative logic (thesis Chapter 6) as a
// whole: name parsing, the pass-through before any conflict, and a small
// kinematic closed loop (as in baseline_closed_loop_test.cpp: a lagged
// point-mass host, a straight intruder, an ideal tracker) in which
// CAS-30-500-TP must turn a head-on and a crossing NMAC into misses, the same
// way on every run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "core/units.hpp"
#include "logic/baseline/resolution.hpp"
#include "logic/deliberative/deliberative_logic.hpp"
#include "logic/logic_factory.hpp"

namespace cafarm {
namespace {

std::string error_of(const std::string& name) {
  try {
    validate_logic_name(name);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(DeliberativeParams, DefaultsAndNames) {
  const DeliberativeParams p;
  EXPECT_TRUE(p.validate().empty());
  EXPECT_DOUBLE_EQ(p.planning_period_s(), 0.5);
  EXPECT_EQ(p.tracker_steps_per_plan(), 5);
  EXPECT_EQ(p.solver, "sqp");
  EXPECT_EQ(p.name(), "CAS-30-500-TP");

  const DeliberativeParams q = DeliberativeParams::from_name("CAS-15-820-TP@5Hz");
  EXPECT_DOUBLE_EQ(q.baseline.detection.time_threshold_s, 15.0);
  EXPECT_DOUBLE_EQ(q.baseline.detection.distance_threshold_m, 820.0 * units::ft);
  EXPECT_EQ(q.tracker_steps_per_plan(), 2);
  EXPECT_EQ(q.name(), "CAS-15-820-TP@5Hz");
  EXPECT_EQ(DeliberativeParams::from_name("CAS-30-500-TP@2Hz").name(), "CAS-30-500-TP");

  auto logic = make_logic("CAS-30-500-TP");
  auto* d = dynamic_cast<DeliberativeLogic*>(logic.get());
  ASSERT_NE(d, nullptr);
  EXPECT_DOUBLE_EQ(logic->update_period_s(), 0.1);  // the tracker's period
  EXPECT_NO_THROW(validate_logic_name("CAS-30-500-TP@10Hz"));
}

TEST(DeliberativeParams, ImprovedNamesSetTheIngredients) {
  const DeliberativeParams thesis = DeliberativeParams::from_name("CAS-30-500-TP");
  EXPECT_EQ(thesis.improvements, Improvements{});
  const DeliberativeParams x = DeliberativeParams::from_name("CAS-30-500-TPX");
  EXPECT_EQ(x.improvements, DeliberativeParams::all_improvements());
  EXPECT_TRUE(x.improvements.error_budget_volume && x.improvements.reactive_candidate &&
              x.improvements.sense_hysteresis && x.improvements.dense_check && x.improvements.host_envelope &&
              x.improvements.fallback && x.improvements.intruder_acceleration);
  EXPECT_EQ(x.name(), "CAS-30-500-TPX");
  EXPECT_EQ(DeliberativeParams::from_name("CAS-30-500-TPX@5Hz").name(), "CAS-30-500-TPX@5Hz");

  const DeliberativeParams one = DeliberativeParams::from_name("CAS-30-500-TP+volume");
  EXPECT_TRUE(one.improvements.error_budget_volume);
  EXPECT_FALSE(one.improvements.reactive_candidate || one.improvements.sense_hysteresis ||
               one.improvements.dense_check || one.improvements.host_envelope || one.improvements.fallback ||
               one.improvements.intruder_acceleration);
  EXPECT_EQ(one.name(), "CAS-30-500-TP+volume");

  const DeliberativeParams less = DeliberativeParams::from_name("CAS-30-500-TPX~reactive@2Hz");
  EXPECT_FALSE(less.improvements.reactive_candidate);
  EXPECT_TRUE(less.improvements.error_budget_volume && less.improvements.host_envelope);
  EXPECT_EQ(less.name(), "CAS-30-500-TPX~reactive");
  // Four of seven on: the ~ form is the shorter; three on: the + form.
  EXPECT_EQ(DeliberativeParams::from_name("CAS-30-500-TP+volume+reactive+hysteresis+dense").name(),
            "CAS-30-500-TPX~envelope~fallback~accel");
  EXPECT_EQ(DeliberativeParams::from_name("CAS-30-500-TPX~volume~reactive~dense~envelope").name(),
            "CAS-30-500-TP+hysteresis+fallback+accel");
  // Every canonical name parses back to the same parameters.
  for (const char* n : {"CAS-30-500-TP+reactive", "CAS-30-500-TPX~dense~envelope", "CAS-20-600-TPX@10Hz"}) {
    EXPECT_EQ(DeliberativeParams::from_name(DeliberativeParams::from_name(n).name()).improvements,
              DeliberativeParams::from_name(n).improvements)
        << n;
  }
  EXPECT_NO_THROW(validate_logic_name("CAS-30-500-TPX"));
  EXPECT_NE(error_of("CAS-30-500-TP+speed").find("ingredient \"speed\": allowed volume"), std::string::npos);
  EXPECT_NE(error_of("CAS-30-500-TP~volume").find("-TP adds ingredients with +"), std::string::npos);
  EXPECT_NE(error_of("CAS-30-500-TPX+volume").find("-TPX removes ingredients with ~"), std::string::npos);
  EXPECT_NE(error_of("CAS-30-500-TP+dense+dense").find("named twice"), std::string::npos);

  // detect10 is an extra, not an ingredient: off in TP and TPX, added with + to either.
  EXPECT_FALSE(x.improvements.fast_detection);
  EXPECT_FALSE(thesis.improvements.fast_detection);
  for (const char* n : {"CAS-30-500-TPX+detect10", "CAS-30-500-TP+detect10", "CAS-30-500-TP+volume+detect10",
                        "CAS-30-500-TPX~accel+detect10@5Hz"}) {
    const DeliberativeParams p = DeliberativeParams::from_name(n);
    EXPECT_TRUE(p.improvements.fast_detection) << n;
    EXPECT_EQ(p.name(), n);
  }
  EXPECT_EQ(DeliberativeParams::from_name("CAS-30-500-TPX+detect10").improvements.fallback, true);
  EXPECT_NE(error_of("CAS-30-500-TPX~detect10").find("detect10 is added with +"), std::string::npos);
  EXPECT_NE(error_of("CAS-30-500-TPX+detect10+detect10").find("named twice"), std::string::npos);

  // blind is the other extra, in the same way.
  EXPECT_FALSE(x.improvements.track_loss_clearance);
  for (const char* n : {"CAS-30-500-TPX+blind", "CAS-30-500-TPX+detect10+blind", "CAS-30-500-TP+blind@5Hz"}) {
    const DeliberativeParams p = DeliberativeParams::from_name(n);
    EXPECT_TRUE(p.improvements.track_loss_clearance) << n;
    EXPECT_EQ(p.name(), n);
  }
  EXPECT_NE(error_of("CAS-30-500-TPX~blind").find("blind is added with +"), std::string::npos);
  EXPECT_NE(error_of("CAS-30-500-TP+blind+blind").find("named twice"), std::string::npos);

  // The planner extras pathrate and between, in the same way.
  EXPECT_FALSE(x.improvements.planner_flight_path_rate);
  EXPECT_FALSE(x.improvements.planner_between_points);
  for (const char* n : {"CAS-30-500-TPX+pathrate", "CAS-30-500-TPX+between", "CAS-30-500-TPX+pathrate+between",
                        "CAS-30-500-TP+between@5Hz"}) {
    const DeliberativeParams p = DeliberativeParams::from_name(n);
    EXPECT_EQ(p.improvements.planner_flight_path_rate, std::string(n).find("pathrate") != std::string::npos) << n;
    EXPECT_EQ(p.improvements.planner_between_points, std::string(n).find("between") != std::string::npos) << n;
    EXPECT_EQ(p.name(), n);
  }
  EXPECT_NE(error_of("CAS-30-500-TPX~pathrate").find("pathrate is added with +"), std::string::npos);
}

// "+blind": a track re-acquired after a Predicted_Track spell counts as
// beyond the FOR (EstimatedConflictResolution) until it has been updated for
// ErrorBudget::reacquisition_settle_s (3 s); without +blind it counts at once.
TEST(DeliberativeLogic, BlindWaitsForAReacquiredTrackToSettle) {
  for (const bool blind : {false, true}) {
    auto logic = make_logic(std::string("CAS-30-500-TPX+detect10") + (blind ? "+blind" : ""));
    double first_resolution_after_loss_s = -1.0;
    for (int k = 0; k <= 80; ++k) {
      const double t = 0.1 * k;
      LogicInput in;
      in.time_s = t;
      in.host.position_m = Vec3(100.0 * t, 0, -3000);
      in.host.velocity_mps = Vec3(100, 0, 0);
      // Head-on, 30 m offset, CPA at 25 s; coasting (Predicted_Track) from 1.0 s to 2.0 s.
      in.track.status = t >= 1.0 - 1e-9 && t < 2.0 - 1e-9 ? TrackStatus::predicted_track : TrackStatus::updated_track;
      in.track.in_field_of_regard = in.track.status == TrackStatus::updated_track;
      in.track.position_m = Vec3(5000.0 - 100.0 * t, 30, -3000);
      in.track.velocity_mps = Vec3(-100, 0, 0);
      in.track.velocity_sigma_mps = Vec3(3, 3, 3);
      in.nominal = ManoeuvreCommand{100.0, 0.0, 0.0};
      const LogicOutput o = logic->update(in);
      if (k == 0) {
        EXPECT_EQ(o.mode, LogicMode::conflict_resolution);
      }
      if (t > 1.5 && t < 2.0) {
        EXPECT_EQ(o.mode, LogicMode::estimated_conflict_resolution);
      }
      if (t >= 2.0 - 1e-9 && first_resolution_after_loss_s < 0.0 && o.mode == LogicMode::conflict_resolution)
        first_resolution_after_loss_s = t;
    }
    // The last Predicted_Track sample is at 1.9 s: settled from 4.9 s on.
    EXPECT_NEAR(first_resolution_after_loss_s, blind ? 4.9 : 2.0, 1e-9) << (blind ? "+blind" : "without +blind");
  }
}

TEST(DeliberativeParams, MalformedNamesAreRefusedNamingTheFormOrField) {
  for (const char* bad : {"CAS-30-TP", "CAS-30-500-TP@2", "CAS-30-500-TP@Hz", "CAS-30-500-TPY",
                          "CAS-30-500-TP+", "CAS-30-500-TPX~",
                          "CAS-30-500-TP ", "CAS-30-500@2Hz-TP", "CAS-x-500-TP", "CAS-30-500-TP@2Hz@2Hz"}) {
    const std::string e = error_of(bad);
    EXPECT_NE(e.find("CAS-<time threshold s>-<distance threshold ft>-TP"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_FALSE(error_of("CAS-30-500-tp").empty());
  EXPECT_NE(error_of("CAS-0-500-TP").find("time_threshold_s = 0"), std::string::npos);
  // 3 Hz is not a whole number of 0.1 s tracker periods.
  const std::string e = error_of("CAS-30-500-TP@3Hz");
  EXPECT_NE(e.find("planning rate"), std::string::npos) << e;
  EXPECT_NE(error_of("CAS-30-500-TP@20Hz").find("planning rate"), std::string::npos);
  DeliberativeParams p;
  p.tracker.cross.upper = -1.0;
  p.weights.deviation_scale_m = 0.0;
  p.solver = "magic";
  const auto errors = p.validate();
  ASSERT_EQ(errors.size(), 4u);  // upper out of its range, then upper < lower (a relation, last)
  EXPECT_NE(errors[0].find("solver"), std::string::npos);
  EXPECT_NE(errors[1].find("tracker.cross.upper_deg"), std::string::npos) << errors[1];
  EXPECT_NE(errors[2].find("weights.deviation_scale_ft"), std::string::npos) << errors[2];
  EXPECT_NE(errors[3].find("tracker.cross: allowed lower < upper"), std::string::npos) << errors[3];
}

TEST(DeliberativeLogic, PassesTheNominalWithoutConflict) {
  auto logic = make_logic("CAS-30-500-TP");
  for (int k = 0; k < 12; ++k) {
    LogicInput in;
    in.time_s = 0.1 * k;
    in.host.position_m = Vec3(100.0 * in.time_s, 0, -3000);
    in.host.velocity_mps = Vec3(100, 0, 0);
    in.track.status = TrackStatus::updated_track;
    in.track.position_m = Vec3(0, 5000, -3000);  // abeam, parallel: no conflict
    in.track.velocity_mps = Vec3(100, 0, 0);
    in.nominal = ManoeuvreCommand{100.0, 0.01 * k, 0.5};
    const LogicOutput o = logic->update(in);
    EXPECT_FALSE(o.alert);
    EXPECT_EQ(o.mode, LogicMode::conflict_detection);
    EXPECT_EQ(o.command.track_rad, in.nominal.track_rad);
    EXPECT_EQ(o.command.vertical_speed_mps, 0.5);
  }
}

struct Geometry {
  const char* name;
  Vec3 host_velocity_mps;
  Vec3 intruder_velocity_mps;
  Vec3 intruder_at_tca_m;  // relative to the host at tca = 40 s
};

struct RunResult {
  bool nmac = false;
  bool alerted = false;
  double min_range_m = 1e300;
  double min_horizontal_m = 1e300;
  std::vector<double> commands;  // every command component, for the repeatability check
  bool cleared = false;          // ConflictClearance was visited
  bool nominal_after_clear = true;  // back in ConflictDetection after a clearance: the nominal command
  int updates_after_clear = 0;
  DeliberativeCounters counters;
};

RunResult run(const Geometry& g, const std::string& logic_name) {
  constexpr double dt = 0.1, tca = 40.0, duration = 50.0;
  auto logic = make_logic(logic_name);
  const int steps_per_update = static_cast<int>(std::lround(logic->update_period_s() / dt));
  Vec3 p_h = Vec3(0, 0, -3000) - tca * g.host_velocity_mps;
  Vec3 p_i = Vec3(0, 0, -3000) + g.intruder_at_tca_m - tca * g.intruder_velocity_mps;
  Vec3 v_h = g.host_velocity_mps;
  const ManoeuvreCommand nominal = command_from_velocity(g.host_velocity_mps, 0.0);
  ManoeuvreCommand cmd = nominal;
  RunResult res;
  const int n = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k <= n; ++k) {
    const double t = k * dt;
    if (k % steps_per_update == 0) {
      LogicInput in;
      in.time_s = t;
      in.host.position_m = p_h;
      in.host.velocity_mps = v_h;
      in.track.status = TrackStatus::updated_track;
      in.track.in_field_of_regard = true;
      in.track.position_m = p_i;
      in.track.velocity_mps = g.intruder_velocity_mps;
      in.nominal = nominal;
      const LogicOutput out = logic->update(in);
      cmd = out.command;
      res.alerted = res.alerted || out.alert;
      if (out.mode == LogicMode::conflict_clearance) res.cleared = true;
      if (res.cleared && out.mode == LogicMode::conflict_detection) {
        ++res.updates_after_clear;
        res.nominal_after_clear = res.nominal_after_clear && out.command.track_rad == nominal.track_rad &&
                                  out.command.ground_speed_mps == nominal.ground_speed_mps && out.all_cleared;
      }
      res.commands.insert(res.commands.end(), {cmd.ground_speed_mps, cmd.track_rad, cmd.vertical_speed_mps});
    }
    const Vec3 r = p_i - p_h;
    res.min_range_m = std::min(res.min_range_m, r.norm());
    res.min_horizontal_m = std::min(res.min_horizontal_m, std::hypot(r.x(), r.y()));
    if (std::hypot(r.x(), r.y()) < 500.0 * units::ft && std::abs(r.z()) < 100.0 * units::ft) res.nmac = true;
    // Lagged host: ground speed tau 5 s, track tau 2 s limited to 9 deg/s, vertical speed tau 2 s.
    const double vg = std::hypot(v_h.x(), v_h.y());
    const double chi = std::atan2(v_h.y(), v_h.x());
    const double vv = -v_h.z();
    const double chi_rate = std::clamp(wrap_pi(cmd.track_rad - chi) / 2.0, -9.0 * units::deg, 9.0 * units::deg);
    v_h = ned_velocity(vg + dt * (cmd.ground_speed_mps - vg) / 5.0, chi + dt * chi_rate,
                       vv + dt * (cmd.vertical_speed_mps - vv) / 2.0);
    p_h += dt * v_h;
    p_i += dt * g.intruder_velocity_mps;
  }
  if (auto* d = dynamic_cast<DeliberativeLogic*>(logic.get())) res.counters = d->state().counters;
  return res;
}

const Geometry kHeadOn{"head-on, 30 m offset", Vec3(100, 0, 0), Vec3(-100, 0, 0), Vec3(0, 30, 0)};
const Geometry kCrossing{"crossing from the left", Vec3(100, 0, 0), Vec3(0, 80, 0), Vec3(20, 0, -15)};

TEST(DeliberativeClosedLoop, ResolvesHeadOnAndCrossingConflicts) {
  for (const Geometry& g : {kHeadOn, kCrossing}) {
    const RunResult unequipped = run(g, "none");
    EXPECT_TRUE(unequipped.nmac) << g.name;
    const RunResult r = run(g, "CAS-30-500-TP");
    EXPECT_TRUE(r.alerted) << g.name;
    EXPECT_FALSE(r.nmac) << g.name << ": min range " << r.min_range_m << " m, horizontal " << r.min_horizontal_m;
    std::printf("%s: min range %.0f m (horizontal %.0f m), planner calls %d, feasible %d, evaluations %ld, "
                "fresh/previous selected %d/%d\n",
                g.name, r.min_range_m, r.min_horizontal_m, r.counters.planner_calls, r.counters.planner_feasible,
                r.counters.planner_evaluations, r.counters.fresh_selected, r.counters.previous_selected);
    EXPECT_GT(r.counters.planner_calls, 10) << g.name;
    EXPECT_GT(r.counters.planner_feasible, 0) << g.name;
    EXPECT_GT(r.counters.fresh_selected, 0) << g.name;
    EXPECT_TRUE(r.cleared) << g.name;
    EXPECT_TRUE(r.nominal_after_clear) << g.name;
    EXPECT_GT(r.updates_after_clear, 0) << g.name;  // Clear of Conflict within the 50 s
  }
}

TEST(DeliberativeClosedLoop, RepeatedRunsAreIdentical) {
  for (const char* logic : {"CAS-30-500-TP", "CAS-30-500-TPX"}) {
    const RunResult a = run(kCrossing, logic);
    const RunResult b = run(kCrossing, logic);
    ASSERT_EQ(a.commands.size(), b.commands.size()) << logic;
    for (std::size_t i = 0; i < a.commands.size(); ++i) ASSERT_EQ(a.commands[i], b.commands[i]) << logic << " " << i;
    EXPECT_EQ(a.counters.planner_evaluations, b.counters.planner_evaluations) << logic;
  }
}

}  // namespace
}  // namespace cafarm

namespace cafarm {
namespace {

TEST(ImprovedClosedLoop, ResolvesHeadOnAndCrossingConflictsAndClears) {
  for (const Geometry& g : {kHeadOn, kCrossing}) {
    const RunResult r = run(g, "CAS-30-500-TPX");
    EXPECT_TRUE(r.alerted) << g.name;
    EXPECT_FALSE(r.nmac) << g.name << ": min range " << r.min_range_m << " m, horizontal " << r.min_horizontal_m;
    std::printf("%s (TPX): min range %.0f m (horizontal %.0f m), planner calls %d, fresh/previous/reactive/fallback "
                "selected %d/%d/%d/%d\n",
                g.name, r.min_range_m, r.min_horizontal_m, r.counters.planner_calls, r.counters.fresh_selected,
                r.counters.previous_selected, r.counters.reactive_selected, r.counters.fallback_selected);
    EXPECT_GT(r.counters.planner_calls, 10) << g.name;
    EXPECT_TRUE(r.cleared) << g.name;
    EXPECT_TRUE(r.nominal_after_clear) << g.name;
  }
  // Every ingredient alone on the thesis's logic resolves the head-on case too.
  for (const std::string& ingredient : DeliberativeParams::ingredient_names()) {
    const RunResult r = run(kHeadOn, "CAS-30-500-TP+" + ingredient);
    EXPECT_FALSE(r.nmac) << ingredient;
  }
}

}  // namespace
}  // namespace cafarm
