// Unit tests of the intruder model (thesis §3.3): limiter (Table 3.3/3.7),
// Gaussian command disturbance (eq. 3.3.2) with fixed seeds, and tracking of
// undisturbed nominal trajectories (eq. 3.3.4).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "core/random.hpp"
#include "encounter/encounter_model.hpp"
#include "core/units.hpp"
#include "intruder/intruder.hpp"

namespace cafarm {
namespace {

constexpr double kDt = 0.1;

TEST(IntruderParams, DefaultsAndValidation) {
  IntruderParams p;
  EXPECT_TRUE(p.validate().empty());
  EXPECT_FALSE(p.command_disturbance);
  EXPECT_NEAR(p.ground_speed_max_mps, 400.0 * units::kt, 1e-12);
  EXPECT_NEAR(p.turn_rate_max_rad_s, 50.0 * units::deg, 1e-15);
  EXPECT_NEAR(p.vertical_speed_max_mps, 6000.0 * units::ft_per_min, 1e-12);
  p.sigma_track_rad = -1.0;
  p.turn_rate_max_rad_s = 0.0;
  const auto errors = p.validate();
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("sigma_track_deg"), std::string::npos);
  EXPECT_NE(errors[1].find("turn_rate_max_deg_s"), std::string::npos);
  EXPECT_THROW(IntruderModel{p}, std::invalid_argument);
}

TEST(IntruderLimiter, GroundSpeedRange) {
  const IntruderModel m{IntruderParams{}};
  EXPECT_NEAR(m.limit({500.0 * units::kt, 0.0, 0.0}, 0.0, kDt).ground_speed_mps, 400.0 * units::kt, 1e-12);
  EXPECT_DOUBLE_EQ(m.limit({-5.0, 0.0, 0.0}, 0.0, kDt).ground_speed_mps, 0.0);
  EXPECT_DOUBLE_EQ(m.limit({123.0, 0.0, 0.0}, 0.0, kDt).ground_speed_mps, 123.0);
  IntruderState s = m.init(Vec3::Zero(), {100.0, 0.0, 0.0});
  for (int k = 0; k < 10; ++k) m.step(s, {150.0, 0.0, 0.0}, nullptr, kDt);
  EXPECT_NEAR(m.truth(s).velocity_mps.norm(), 150.0, 1e-9);
  for (int k = 0; k < 10; ++k) m.step(s, {1000.0, 0.0, 0.0}, nullptr, kDt);
  EXPECT_NEAR(s.ground_speed_mps, 400.0 * units::kt, 1e-12);
}

TEST(IntruderLimiter, VerticalSpeedRange) {
  const IntruderModel m{IntruderParams{}};
  EXPECT_NEAR(m.limit({100.0, 0.0, 8000.0 * units::ft_per_min}, 0.0, kDt).vertical_speed_mps,
              6000.0 * units::ft_per_min, 1e-12);
  EXPECT_NEAR(m.limit({100.0, 0.0, -8000.0 * units::ft_per_min}, 0.0, kDt).vertical_speed_mps,
              -6000.0 * units::ft_per_min, 1e-12);
  IntruderParams tight;
  tight.vertical_speed_min_mps = -3000.0 * units::ft_per_min;  // Table 3.3's value, as an option
  tight.vertical_speed_max_mps = 3000.0 * units::ft_per_min;
  const IntruderModel t{tight};
  IntruderState s = t.init(Vec3::Zero(), {100.0, 0.0, 5000.0 * units::ft_per_min});
  EXPECT_NEAR(t.truth(s).velocity_mps.z(), -3000.0 * units::ft_per_min, 1e-12);
}

TEST(IntruderLimiter, TurnRateAndShortestWay) {
  const IntruderModel m{IntruderParams{}};
  IntruderState s = m.init(Vec3::Zero(), {100.0, 0.0, 0.0});
  const ManoeuvreCommand c{100.0, 90.0 * units::deg, 0.0};
  for (int k = 0; k < 10; ++k) {
    const double before = s.track_rad;
    m.step(s, c, nullptr, kDt);
    EXPECT_NEAR(s.track_rad - before, 5.0 * units::deg, 1e-12);  // 50 deg/s
  }
  for (int k = 0; k < 10; ++k) m.step(s, c, nullptr, kDt);
  EXPECT_NEAR(s.track_rad, 90.0 * units::deg, 1e-12);
  // From 170 deg to -170 deg is 20 deg to the right through 180.
  s = m.init(Vec3::Zero(), {100.0, 170.0 * units::deg, 0.0});
  m.step(s, {100.0, -170.0 * units::deg, 0.0}, nullptr, kDt);
  EXPECT_NEAR(s.track_rad, 175.0 * units::deg, 1e-12);
  m.step(s, {100.0, -170.0 * units::deg, 0.0}, nullptr, kDt);
  EXPECT_NEAR(s.track_rad, 180.0 * units::deg, 1e-12);
  m.step(s, {100.0, -170.0 * units::deg, 0.0}, nullptr, kDt);
  EXPECT_NEAR(s.track_rad, -175.0 * units::deg, 1e-12);
}

TEST(IntruderKinematics, ConstantVelocityIsExact) {
  const IntruderModel m{IntruderParams{}};
  const ManoeuvreCommand c{120.0, 30.0 * units::deg, -1500.0 * units::ft_per_min};
  const Vec3 p0(1000.0, -2000.0, -2500.0);
  IntruderState s = m.init(p0, c);
  for (int k = 0; k < 500; ++k) m.step(s, c, nullptr, kDt);
  const Vec3 v = ned_velocity(120.0, 30.0 * units::deg, -1500.0 * units::ft_per_min);
  EXPECT_LT((s.position_m - (p0 + 50.0 * v)).norm(), 1e-8);
  EXPECT_LT((m.truth(s).velocity_mps - v).norm(), 1e-12);
  EXPECT_NEAR(s.time_s, 50.0, 1e-9);
}

// A coordinated turn at 3 deg/s while accelerating and climbing, given
// analytically; the command at the end of each step is fed in.
TEST(IntruderKinematics, FollowsATurningNominalTrajectory) {
  const IntruderModel m{IntruderParams{}};
  const double v = 100.0, omega = 3.0 * units::deg, vv = 10.0;
  auto command = [&](double t) { return ManoeuvreCommand{v, wrap_pi(omega * t), vv}; };
  auto position = [&](double t) {
    const double r = v / omega;
    return Vec3(r * std::sin(omega * t), r * (1.0 - std::cos(omega * t)), -vv * t);
  };
  IntruderState s = m.init(Vec3::Zero(), command(0.0));
  double worst = 0.0;
  for (int k = 1; k <= 500; ++k) {
    m.step(s, command(k * kDt), nullptr, kDt);
    worst = std::max(worst, (s.position_m - position(k * kDt)).norm());
  }
  // Trapezoid chord error per step v omega^2 dt^3 / 12: about 0.01 m over 50 s.
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(std::abs(s.position_m.y()), 1000.0);  // it really turned (150 deg)
}

// Velocity samples linear in between, positions their trapezoid integral:
// the form that nominal_command() interpolates. Followed to rounding.
TEST(IntruderKinematics, FollowsLinearlyInterpolatedNominalExactly) {
  const IntruderModel m{IntruderParams{}};
  auto velocity = [](int k) {
    const double t = k * kDt;
    const double vg = 80.0 + 0.5 * t;
    const double chi = 0.02 * t;
    const double vv = t < 20.0 ? 0.0 : 0.4 * (t - 20.0);
    return ned_velocity(vg, chi, vv);
  };
  auto command = [&](int k) {
    const Vec3 vel = velocity(k);
    return ManoeuvreCommand{vel.head<2>().norm(), std::atan2(vel.y(), vel.x()), -vel.z()};
  };
  IntruderState s = m.init(Vec3::Zero(), command(0));
  Vec3 nominal = Vec3::Zero();
  for (int k = 1; k <= 500; ++k) {
    nominal += 0.5 * kDt * (velocity(k - 1) + velocity(k));
    m.step(s, command(k), nullptr, kDt);
  }
  EXPECT_LT((s.position_m - nominal).norm(), 1e-8);
}

// The encounter model's own nominal trajectories (one of each of the 38 sets),
// fed as the closed loop should: the command at the end of each step.
TEST(IntruderKinematics, FollowsGeneratedEncounterNominals) {
  const EncounterModel model(load_encounter_tables(default_encounter_tables_path()));
  const IntruderModel m{IntruderParams{}};
  double worst = 0.0;
  for (std::uint64_t index = 0; index < 38; ++index) {
    const Encounter e = model.generate(11, index);
    const NominalTrajectory& nominal = e.intruder_nominal;
    IntruderState s = m.init(nominal.position_m.front(), nominal_command(nominal, 0.0));
    for (std::size_t k = 1; k < nominal.position_m.size(); ++k) {
      m.step(s, nominal_command(nominal, static_cast<double>(k) * nominal.dt_s), nullptr, nominal.dt_s);
      worst = std::max(worst, (s.position_m - nominal.position_m[k]).norm());
    }
  }
  EXPECT_LT(worst, 0.05);
}

TEST(IntruderDisturbance, OffMeansTheStreamIsIgnored) {
  const IntruderModel m{IntruderParams{}};
  const ManoeuvreCommand c{100.0, 1.0, 2.0};
  IntruderState a = m.init(Vec3::Zero(), c), b = a;
  RandomStream rng(1, 1, streams::intruder_disturbance);
  for (int k = 0; k < 100; ++k) {
    m.step(a, c, &rng, kDt);
    m.step(b, c, nullptr, kDt);
  }
  EXPECT_EQ(a.position_m, b.position_m);
}

TEST(IntruderDisturbance, StatisticsMatchTheSigmas) {
  IntruderParams p;
  p.command_disturbance = true;
  p.sigma_ground_speed_mps = 2.0;
  p.sigma_track_rad = 1.0 * units::deg;
  p.sigma_vertical_speed_mps = 1.5;
  const IntruderModel m{p};
  const ManoeuvreCommand c{100.0, 0.5, 0.0};
  IntruderState s = m.init(Vec3::Zero(), c);
  RandomStream rng(42, 7, streams::intruder_disturbance);
  const int n = 20000;
  double sv = 0, sv2 = 0, sc = 0, sc2 = 0, sz = 0, sz2 = 0;
  for (int k = 0; k < n; ++k) {
    m.step(s, c, &rng, kDt);
    const double ev = s.ground_speed_mps - c.ground_speed_mps;
    const double ec = wrap_pi(s.track_rad - c.track_rad);
    const double ez = s.vertical_speed_mps - c.vertical_speed_mps;
    sv += ev, sv2 += ev * ev, sc += ec, sc2 += ec * ec, sz += ez, sz2 += ez * ez;
  }
  const double rn = std::sqrt(static_cast<double>(n));
  EXPECT_NEAR(sv / n, 0.0, 4.0 * 2.0 / rn);
  EXPECT_NEAR(std::sqrt(sv2 / n), 2.0, 0.03 * 2.0);
  EXPECT_NEAR(sc / n, 0.0, 4.0 * p.sigma_track_rad / rn);
  EXPECT_NEAR(std::sqrt(sc2 / n), p.sigma_track_rad, 0.03 * p.sigma_track_rad);
  EXPECT_NEAR(sz / n, 0.0, 4.0 * 1.5 / rn);
  EXPECT_NEAR(std::sqrt(sz2 / n), 1.5, 0.03 * 1.5);
  // White noise on the command: the position error is a random walk of
  // RMS sqrt(n) dt sqrt(sigma_Vg^2 + (Vg sigma_chi)^2 + sigma_Vv^2) (about 43 m).
  const Vec3 nominal = n * kDt * ned_velocity(100.0, 0.5, 0.0);
  const double walk = rn * kDt * std::sqrt(4.0 + std::pow(100.0 * p.sigma_track_rad, 2) + 2.25);
  EXPECT_LT((s.position_m - nominal).norm(), 4.0 * walk);
  EXPECT_GT((s.position_m - nominal).norm(), 0.0);
}

TEST(IntruderDisturbance, SameSeedSameTrajectoryOtherSeedOther) {
  IntruderParams p;
  p.command_disturbance = true;
  const IntruderModel m{p};
  const ManoeuvreCommand c{150.0, -2.0, -5.0};
  auto run = [&](std::uint64_t seed) {
    IntruderState s = m.init(Vec3(10.0, 20.0, -3000.0), c);
    RandomStream rng(seed, 11, streams::intruder_disturbance);
    for (int k = 0; k < 500; ++k) m.step(s, c, &rng, kDt);
    return s.position_m;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

TEST(IntruderDisturbance, DisturbedCommandIsStillLimited) {
  IntruderParams p;
  p.command_disturbance = true;
  p.sigma_ground_speed_mps = 50.0;
  p.sigma_track_rad = 30.0 * units::deg;
  p.sigma_vertical_speed_mps = 20.0;
  const IntruderModel m{p};
  const ManoeuvreCommand c{400.0 * units::kt, 0.0, 6000.0 * units::ft_per_min};
  IntruderState s = m.init(Vec3::Zero(), c);
  RandomStream rng(3, 3, streams::intruder_disturbance);
  for (int k = 0; k < 2000; ++k) {
    const double before = s.track_rad;
    m.step(s, c, &rng, kDt);
    ASSERT_LE(s.ground_speed_mps, 400.0 * units::kt + 1e-12);
    ASSERT_GE(s.ground_speed_mps, 0.0);
    ASSERT_LE(s.vertical_speed_mps, 6000.0 * units::ft_per_min + 1e-12);
    ASSERT_LE(std::abs(wrap_pi(s.track_rad - before)), 5.0 * units::deg + 1e-12);
  }
}

}  // namespace
}  // namespace cafarm
