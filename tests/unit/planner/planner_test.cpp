// Unit tests of the trajectory planning algorithm (thesis Chapter 5, Appendix C).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/isa.hpp"
#include "core/random.hpp"
#include "planner/cases.hpp"
#include "planner/hooke_jeeves.hpp"
#include "planner/problem.hpp"
#include "planner/solver.hpp"
#include "planner/solver_internal.hpp"

namespace cafarm::planner {
namespace {

// Host at 8000 ft, 100 m/s, flying along `track`; intruder as given (relative to host).
PlanningInputs make_inputs(double track_rad, const Vec3& intr_rel_m, const Vec3& intr_vel_mps,
                           double host_vs_mps = 0.0) {
  PlanningInputs in;
  const Vec3 hp(1000.0, -2000.0, -8000.0 * units::ft);
  in.host = steady_host_state(hp, ned_velocity(100.0, track_rad, host_vs_mps), 0.0);
  in.intruder.position_m = hp + intr_rel_m;
  in.intruder.velocity_mps = intr_vel_mps;
  in.route = straight_route(in.host);
  return in;
}

PlanningInputs head_on_inputs() {
  // Intruder 4 km ahead, 90 m/s towards the host, 30 m to the side: tcpa ~ 21 s.
  return make_inputs(0.3, ned_velocity(4000.0, 0.3, 0.0) + Vec3(-30.0 * std::sin(0.3), 30.0 * std::cos(0.3), 0.0),
                     ned_velocity(90.0, 0.3 + std::numbers::pi, 0.0));
}

PlanningInputs crossing_inputs() {
  // Intruder from the right at 90 deg, both reach the same point in 20 s.
  const double t = 20.0;
  const Vec3 meet = ned_velocity(100.0 * t, 0.0, 0.0);
  const Vec3 iv = ned_velocity(80.0, -std::numbers::pi / 2, 0.0);  // flying west
  return make_inputs(0.0, meet - iv * t, iv);
}

PlanningInputs overtaking_inputs() {
  // Slower intruder 800 m ahead on the same track, 60 m/s: tcpa = 20 s.
  return make_inputs(1.0, ned_velocity(800.0, 1.0, 0.0), ned_velocity(60.0, 1.0, 0.0));
}

// ---------------------------------------------------------------------------

TEST(PlannerPolynomial, MeetsAllEightBoundaryConditions) {
  RandomStream rs(7, 0, "planner-test");
  for (int trial = 0; trial < 200; ++trial) {
    const double tf = rs.uniform(5.0, 60.0);
    std::array<double, 8> b;
    for (double& x : b) x = rs.uniform(-1.0, 1.0);
    b[0] *= 1000.0;
    b[4] *= 5000.0;
    b[1] *= 150.0;
    b[5] *= 150.0;
    b[2] *= 10.0;
    b[6] *= 10.0;
    b[3] *= 50.0;
    b[7] *= 50.0;
    const std::array<double, 8> a = poly_coefficients(b, tf);
    const PolyValue<double> v0 = poly_evaluate(a, 0.0), vf = poly_evaluate(a, tf);
    const double got[8] = {v0.p, v0.v, v0.a, v0.j, vf.p, vf.v, vf.a, vf.j};
    double mag = 0.0;
    for (double x : b) mag = std::max(mag, std::fabs(x));
    for (int k = 0; k < 8; ++k) EXPECT_NEAR(got[k], b[k], 1e-12 * mag * 50.0) << "trial " << trial << " bc " << k;
  }
}

TEST(PlannerPolynomial, DerivativesAreConsistent) {
  const std::array<double, 8> b = {0.0, 100.0, 1.0, 0.2, 2900.0, 95.0, -0.5, 0.1};
  const std::array<double, 8> a = poly_coefficients(b, 30.0);
  const double h = 1e-4;
  for (double t : {3.0, 11.0, 27.0}) {
    const PolyValue<double> m = poly_evaluate(a, t - h), c = poly_evaluate(a, t), p = poly_evaluate(a, t + h);
    EXPECT_NEAR((p.p - m.p) / (2 * h), c.v, 1e-5);
    EXPECT_NEAR((p.v - m.v) / (2 * h), c.a, 1e-6);
    EXPECT_NEAR((p.a - m.a) / (2 * h), c.j, 1e-6);
  }
}

// Integrates eq. 5.2.3 with the controls recovered by the inverse dynamics and
// checks that the positions of the flat output are reproduced.
TEST(PlannerInverseDynamics, ForwardIntegrationReproducesPositions) {
  const PlanningProblem pb(head_on_inputs(), PlannerParams{});
  VecZ z = pb.unscale(pb.initial_guess());
  z[1] = 2900.0;
  z[2] = 20.0 * units::deg;
  z[3] = -60.0;
  z[4] = 0.01;
  z[8] = -0.02;
  z[10] = 0.2;
  z[14] = pb.initial_track() + 25.0 * units::deg;
  const VecZ zb = pb.scale(z);
  const double dt = 0.01;
  const std::vector<TrajectorySample> s = pb.sample(zb, dt / 2.0);  // half steps for RK4 midpoints
  double x[6] = {0.0, 0.0, 0.0, s[0].speed_mps, s[0].track_rad, s[0].flight_path_rad};
  const Vec3 origin = pb.inputs().host.position_m;
  double max_err = 0.0;
  for (size_t k = 0; k + 2 < s.size(); k += 2) {
    auto f = [&](const TrajectorySample& u, const double (&xs)[6], double (&d)[6]) {
      planning_dynamics(xs, u.throttle, u.load_factor, u.bank_rad, pb.model(), d);
    };
    double k1[6], k2[6], k3[6], k4[6], xt[6];
    f(s[k], x, k1);
    for (int i = 0; i < 6; ++i) xt[i] = x[i] + 0.5 * dt * k1[i];
    f(s[k + 1], xt, k2);
    for (int i = 0; i < 6; ++i) xt[i] = x[i] + 0.5 * dt * k2[i];
    f(s[k + 1], xt, k3);
    for (int i = 0; i < 6; ++i) xt[i] = x[i] + dt * k3[i];
    f(s[k + 2], xt, k4);
    for (int i = 0; i < 6; ++i) x[i] += dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    const Vec3 p = s[k + 2].position_m - origin;
    max_err = std::max(max_err, (Vec3(x[0], x[1], x[2]) - p).norm());
    EXPECT_NEAR(x[3], s[k + 2].speed_mps, 1e-3);
  }
  EXPECT_LT(max_err, 0.05);  // metres over 30 s
  // The bank rate is the time derivative of the bank angle.
  for (size_t k = 10; k + 10 < s.size(); k += 200) {
    const double fd = (s[k + 1].bank_rad - s[k - 1].bank_rad) / dt;
    EXPECT_NEAR(s[k].bank_rate_rad_s, fd, 1e-5);
  }
}

// The cheaper samplers (issue 14) give exactly sample()'s numbers: one instant
// (sample_at), the kinematics the tracker follows (sample_kinematics), and the
// positions of min_volume_ratio / min_range_m; track_and_flight_path gives the
// angles inverse_dynamics gives, and its NLP form leaves them out only.
TEST(PlannerSampling, CheapSamplersGiveSamplesBitsExactly) {
  const PlanningProblem pb(crossing_inputs(), PlannerParams{});
  VecZ z = pb.unscale(pb.initial_guess());
  z[2] = 15.0 * units::deg;
  z[3] = -40.0;
  z[9] = 0.03;
  z[13] = 2.0 * units::deg;
  const VecZ zb = pb.scale(z);
  for (const double dt : {0.1, 0.5, 0.7, 30.0, 45.0}) {
    const std::vector<TrajectorySample> full = pb.sample(zb, dt);
    const std::vector<KinematicSample> kin = pb.sample_kinematics(zb, dt);
    ASSERT_EQ(kin.size(), full.size()) << dt;
    double min_range = 1e300;
    for (std::size_t k = 0; k < full.size(); ++k) {
      EXPECT_EQ(kin[k].t_s, full[k].t_s);
      EXPECT_EQ(kin[k].position_m, full[k].position_m);
      EXPECT_EQ(kin[k].velocity_mps, full[k].velocity_mps);
      EXPECT_EQ(kin[k].acceleration_mps2, full[k].acceleration_mps2);
      const TrajectorySample one = pb.sample_at(zb, full[k].t_s);
      EXPECT_EQ(one.position_m, full[k].position_m);
      EXPECT_EQ(one.jerk_mps3, full[k].jerk_mps3);
      EXPECT_EQ(one.bank_rate_rad_s, full[k].bank_rate_rad_s);
      EXPECT_EQ(one.track_rad, full[k].track_rad);
      const TrackAndFlightPath angles = track_and_flight_path(full[k].velocity_mps.x(), full[k].velocity_mps.y(),
                                                              full[k].velocity_mps.z());
      EXPECT_EQ(angles.track, full[k].track_rad);
      EXPECT_EQ(angles.flight_path, full[k].flight_path_rad);
      const Vec3 d = pb.inputs().intruder.position_m + pb.inputs().intruder.velocity_mps * full[k].t_s - full[k].position_m;
      min_range = std::min(min_range, d.norm());
    }
    EXPECT_EQ(pb.min_range_m(zb, dt), min_range) << dt;
  }
  // The NLP's form: the same bank, load factor, throttle and rates; no attitude angles.
  const double v[3] = {70.0, 12.0, -3.0}, a[3] = {0.4, 1.5, 0.2}, j[3] = {0.01, -0.03, 0.02};
  const FlatState<double> with = inverse_dynamics(v, a, j, pb.model());
  const FlatState<double> without = inverse_dynamics<double, false>(v, a, j, pb.model());
  EXPECT_EQ(without.bank, with.bank);
  EXPECT_EQ(without.bank_rate, with.bank_rate);
  EXPECT_EQ(without.load_factor, with.load_factor);
  EXPECT_EQ(without.throttle, with.throttle);
  EXPECT_EQ(without.speed_rate, with.speed_rate);
  EXPECT_EQ(without.flight_path_rate, with.flight_path_rate);
  EXPECT_EQ(without.track, 0.0);
  EXPECT_EQ(without.track_rate, 0.0);
}

// ---------------------------------------------------------------------------
// Constraint sign conventions.

TEST(PlannerConstraints, InsideEveryLimitNoPositiveElement) {
  // Straight level flight, intruder far away and diverging.
  const PlanningInputs in = make_inputs(0.5, Vec3(-20000.0, 0.0, 0.0), ned_velocity(80.0, 3.5, 0.0));
  const PlanningProblem pb(in, PlannerParams{});
  VecZ z = VecZ::Zero();
  z[0] = 100.0;
  z[1] = 3000.0;
  z[14] = pb.initial_track();
  const Eigen::VectorXd c = pb.constraints(pb.scale(z));
  ASSERT_EQ(c.size(), 17 * 31 + 1);
  EXPECT_LT(c.maxCoeff(), 0.0);
  EXPECT_EQ(pb.classify(pb.summarize(c)), ResultClass::feasible);
}

struct PointZero {
  PlanningInputs in;
  VecZ z;
};

// A turning (right or left), climbing or descending, accelerating or decelerating
// start, with a bank rate from the initial jerk.
PointZero manoeuvring_start(double sign) {
  const double track = 0.4;
  const Vec3 v = ned_velocity(100.0, track, sign * 2.0);
  PointZero p;
  p.in.host = steady_host_state(Vec3(0.0, 0.0, -2500.0), v, sign * 20.0 * units::deg);
  p.in.host.acceleration_mps2 += sign * 0.15 * v.normalized();
  p.in.intruder.position_m = Vec3(-30000.0, 0.0, -2500.0);
  p.in.intruder.velocity_mps = Vec3(-50.0, 0.0, 0.0);
  p.in.route = straight_route(p.in.host);
  const PlanningProblem pb(p.in, PlannerParams{});
  p.z = pb.unscale(pb.initial_guess());
  const Vec3 lateral(-std::sin(track), std::cos(track), 0.0);
  for (int k = 0; k < 3; ++k) p.z[7 + k] = sign * 0.5 * lateral[k];
  return p;
}

std::vector<int> positive_types_at_point0(const PlanningInputs& in, const PlannerParams& params, const VecZ& z) {
  const PlanningProblem pb(in, params);
  const Eigen::VectorXd c = pb.constraints(pb.scale(z));
  std::vector<int> out;
  for (int k = 0; k < kConstraintsPerPoint; ++k)
    if (c[k] > 0.0) out.push_back(k);
  return out;
}

TEST(PlannerConstraints, PushingEachLimitMakesExactlyItsElementPositive) {
  for (double sign : {1.0, -1.0}) {
    const PointZero s = manoeuvring_start(sign);
    const PlannerParams base;
    const std::vector<int> base_pos = positive_types_at_point0(s.in, base, s.z);
    ASSERT_TRUE(base_pos.empty()) << "sign " << sign << " first positive type " << base_pos.front();
    const PlanningProblem pb(s.in, base);
    const TrajectorySample t0 = pb.sample(pb.scale(s.z), 1.0).front();
    const double h0 = 2500.0, V0 = t0.speed_mps;
    ASSERT_GT(std::fabs(t0.bank_rad), 0.1);
    ASSERT_GT(sign * t0.bank_rate_rad_s, 0.0);
    const double qsmg = 0.5 * isa_density(h0) * V0 * V0 * base.wing_area_m2 / (base.mass_kg * units::g0);

    struct Push {
      int expected;
      std::function<void(PlannerParams&)> apply;
      PlanningInputs in;
    };
    std::vector<Push> pushes;
    auto add = [&](int k, std::function<void(PlannerParams&)> f) { pushes.push_back({k, std::move(f), s.in}); };
    if (sign > 0) {
      add(kThrottleMax, [&](PlannerParams& p) { p.throttle_max = t0.throttle - 0.05; });
      add(kBankMax, [&](PlannerParams& p) { p.bank_max_rad = std::fabs(t0.bank_rad) - 0.02; });
      add(kLoadMax, [&](PlannerParams& p) { p.load_factor_structural = t0.load_factor - 0.02; });
      add(kDownMax, [&](PlannerParams& p) { p.altitude_min_m = h0 + 10.0; });
      add(kSpeedMax, [&](PlannerParams& p) { p.speed_max_mps = V0 - 1.0; });
      add(kDownRateMin, [&](PlannerParams& p) { p.vertical_speed_max_mps = 1.5; });  // climbing
      add(kSpeedRateMax, [&](PlannerParams& p) { p.speed_rate_max_mps2 = 0.1; });
      add(kBankRateMax, [&](PlannerParams& p) { p.bank_rate_max_rad_s = 0.9 * std::fabs(t0.bank_rate_rad_s); });
    } else {
      add(kThrottleMin, [&](PlannerParams& p) { p.throttle_min = t0.throttle + 0.05; });
      add(kBankMin, [&](PlannerParams& p) { p.bank_max_rad = std::fabs(t0.bank_rad) - 0.02; });
      add(kLoadMin, [&](PlannerParams& p) {
        p.alpha_min_rad = ((t0.load_factor + 0.05) / qsmg - p.cl0) / p.cl_alpha_per_rad;
      });
      add(kDownMin, [&](PlannerParams& p) { p.altitude_max_m = h0 - 10.0; });
      add(kSpeedMin, [&](PlannerParams& p) { p.speed_min_mps = V0 + 1.0; });
      add(kDownRateMax, [&](PlannerParams& p) { p.vertical_speed_max_mps = 1.5; });  // descending
      add(kSpeedRateMin, [&](PlannerParams& p) { p.speed_rate_max_mps2 = 0.1; });
      add(kBankRateMin, [&](PlannerParams& p) { p.bank_rate_max_rad_s = 0.9 * std::fabs(t0.bank_rate_rad_s); });
    }
    // Obstacle: intruder 20 m from the host at t = 0.
    Push obstacle{kObstacle, [](PlannerParams&) {}, s.in};
    obstacle.in.intruder.position_m = s.in.host.position_m + Vec3(20.0, 0.0, 0.0);
    pushes.push_back(obstacle);

    for (const Push& push : pushes) {
      PlannerParams p = base;
      push.apply(p);
      ASSERT_TRUE(p.validate().empty()) << p.validate().front();
      const std::vector<int> pos = positive_types_at_point0(push.in, p, s.z);
      ASSERT_EQ(pos.size(), 1u) << "constraint " << push.expected << " sign " << sign;
      EXPECT_EQ(pos[0], push.expected) << "sign " << sign;
    }
  }
}

TEST(PlannerConstraints, FinalRangeRateSign) {
  // Intruder ahead and approaching at t_f -> positive final element; behind and
  // receding -> negative.
  const PlanningProblem closing(make_inputs(0.0, Vec3(20000.0, 0.0, 0.0), Vec3(-50.0, 0.0, 0.0)), PlannerParams{});
  const PlanningProblem opening(make_inputs(0.0, Vec3(-20000.0, 0.0, 0.0), Vec3(-50.0, 0.0, 0.0)), PlannerParams{});
  VecZ z = VecZ::Zero();
  z[0] = 100.0;
  z[1] = 3000.0;
  EXPECT_GT(closing.constraints(closing.scale(z))[17 * 31], 0.0);
  EXPECT_LT(opening.constraints(opening.scale(z))[17 * 31], 0.0);
}

TEST(PlannerConstraints, ResultClassesOfTable53) {
  const PlanningProblem pb(head_on_inputs(), PlannerParams{});
  ConstraintSummary s;
  s.max_violation_pct = 0.5;
  EXPECT_EQ(pb.classify(s), ResultClass::feasible);
  s.max_violation_pct = 5.0;
  EXPECT_EQ(pb.classify(s), ResultClass::acceptable);
  s = {};
  s.max_violation_pct = s.max_obstacle_violation_pct = 40.0;
  s.max_performance_violation_pct = 3.0;
  EXPECT_EQ(pb.classify(s), ResultClass::infeasible_obstacle);
  s.max_performance_violation_pct = 40.0;
  EXPECT_EQ(pb.classify(s), ResultClass::both_infeasible);
  s.max_obstacle_violation_pct = 0.0;
  EXPECT_EQ(pb.classify(s), ResultClass::infeasible_performance);
}

TEST(PlannerParams, ValidateNamesTheField) {
  EXPECT_TRUE(PlannerParams{}.validate().empty());
  EXPECT_TRUE(HookeJeevesParams{}.validate().empty());
  PlannerParams p;
  p.horizon_s = -1.0;
  const std::vector<std::string> e = p.validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NE(e[0].find("horizon_s"), std::string::npos);
}

TEST(PlannerProblem, ProtectedVolumeAndConstants) {
  const PlanningProblem pb(head_on_inputs(), PlannerParams{});
  // n_z,max at 8000 ft, 100 m/s is the structural 2.5 (js31.md table).
  EXPECT_DOUBLE_EQ(pb.load_factor_max(), 2.5);
  EXPECT_NEAR(load_factor_max(PlannerParams{}, 20000 * units::ft, 90.0), 1.77, 0.01);
  EXPECT_NEAR(load_factor_max(PlannerParams{}, 10000 * units::ft, 80.0), 1.94, 0.01);
  // Scaling round trip.
  const VecZ zb = pb.initial_guess();
  EXPECT_LT((pb.scale(pb.unscale(zb)) - zb).norm(), 1e-12);
  EXPECT_LE(zb.cwiseAbs().maxCoeff(), 1.0);
  // eq. 5.3.19 round trip.
  const VecZ z = pb.unscale(zb);
  EXPECT_LT((pb.z_from_xi(pb.xi_from_z(z)) - z).norm(), 1e-9);
}

// ---------------------------------------------------------------------------
// Hooke-Jeeves (Algorithms C.1/C.2).

TEST(PlannerHookeJeeves, MinimisesRosenbrock) {
  const Objective rosen = [](const Eigen::VectorXd& x) {
    return 100.0 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1.0 - x[0], 2);
  };
  HookeJeevesOptions o;
  o.step_sizes = hooke_jeeves_steps(1.3, 80);
  o.directions = Eigen::VectorXd::Constant(2, 1.0);
  o.max_evaluations = 200000;
  o.objective_target = -1.0;  // never reached: run to tolerance
  o.objective_tolerance = 1e-12;
  const HookeJeevesResult r = hooke_jeeves(rosen, Eigen::Vector2d(-1.2, 1.0), o);
  EXPECT_NEAR(r.x[0], 1.0, 1e-3);
  EXPECT_NEAR(r.x[1], 1.0, 2e-3);
  EXPECT_LT(r.f, 1e-6);
}

TEST(PlannerHookeJeeves, ObeysEvaluationBudgetAndIsDeterministic) {
  int calls = 0;
  const Objective rosen = [&](const Eigen::VectorXd& x) {
    ++calls;
    return 100.0 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(1.0 - x[0], 2);
  };
  HookeJeevesOptions o;
  o.step_sizes = hooke_jeeves_steps(1.3, 21);
  o.directions = Eigen::VectorXd::Constant(2, 0.1);
  o.objective_target = -1.0;
  for (int budget : {1, 10, 100, 1000}) {
    calls = 0;
    o.max_evaluations = budget;
    const HookeJeevesResult r = hooke_jeeves(rosen, Eigen::Vector2d(-1.2, 1.0), o);
    EXPECT_EQ(r.evaluations, calls);
    EXPECT_LE(r.evaluations, budget + 2 * (2 * 2 + 1)) << "budget " << budget;
    const HookeJeevesResult again = hooke_jeeves(rosen, Eigen::Vector2d(-1.2, 1.0), o);
    EXPECT_EQ(again.x, r.x);
    EXPECT_EQ(again.evaluations, r.evaluations);
  }
  // Target reached -> flag 2.
  o.max_evaluations = 100000;
  o.objective_target = 1.0;
  EXPECT_EQ(hooke_jeeves(rosen, Eigen::Vector2d(-1.2, 1.0), o).flag, HookeJeevesFlag::target_optimal);
}

TEST(PlannerHookeJeeves, RespectsTheBox) {
  const Objective lin = [](const Eigen::VectorXd& x) { return x[0] + x[1]; };
  HookeJeevesOptions o;
  o.step_sizes = hooke_jeeves_steps(1.3, 21);
  o.directions = Eigen::VectorXd::Constant(2, 0.1);
  o.objective_target = -1e9;
  o.lower = Eigen::VectorXd::Constant(2, -1.0);
  o.upper = Eigen::VectorXd::Constant(2, 1.0);
  const HookeJeevesResult r = hooke_jeeves(lin, Eigen::Vector2d(0.3, 0.2), o);
  EXPECT_NEAR(r.x[0], -1.0, 1e-12);
  EXPECT_NEAR(r.x[1], -1.0, 1e-12);
}

// ---------------------------------------------------------------------------
// Gradients (AD) against finite differences.

TEST(PlannerGradients, AutoDiffMatchesFiniteDifferences) {
  for (const PlanningInputs& in : {head_on_inputs(), crossing_inputs()}) {
    const PlanningProblem pb(in, PlannerParams{});
    GradientEvaluator ev(pb);
    RandomStream rs(11, 0, "planner-grad");
    for (int trial = 0; trial < 3; ++trial) {
      VecZ x;
      for (int i = 0; i < kNumVariables; ++i) x[i] = rs.uniform(-0.6, 0.6);
      ev.evaluate(x.data());
      // The AD values equal the double evaluation.
      const Eigen::VectorXd c = pb.constraints(x);
      EXPECT_LT((c - ev.c).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + c.cwiseAbs().maxCoeff()));
      EXPECT_NEAR(pb.cost(x), ev.cost, 1e-12 * (1.0 + std::fabs(ev.cost)));
      // Central differences; the tolerance allows for the rounding noise of c
      // (elements up to ~1e3 % after the normalisation of eq. 5.4.12-5.4.13).
      const double h = 1e-5;
      for (int i = 0; i < kNumVariables; ++i) {
        VecZ xp = x, xm = x;
        xp[i] += h;
        xm[i] -= h;
        const Eigen::VectorXd fd = (pb.constraints(xp) - pb.constraints(xm)) / (2 * h);
        for (int k = 0; k < fd.size(); ++k)
          ASSERT_NEAR(ev.jac(k, i), fd[k], 1e-4 * (1.0 + std::fabs(fd[k])) + 2e-12 * (1.0 + std::fabs(c[k])) / h)
              << "c " << k << " var " << i;
        const double fdc = (pb.cost(xp) - pb.cost(xm)) / (2 * h);
        EXPECT_NEAR(ev.grad[i], fdc, 1e-4 * (1.0 + std::fabs(fdc))) << "cost var " << i;
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Planning scenarios: one conformance check per solver where it must succeed.

void expect_resolved(const PlanningInputs& in, const std::string& solver_name, const char* what,
                     const SolverBudget& budget = {}) {
  const PlanningProblem pb(in, PlannerParams{});
  const PlanResult r = make_solver(solver_name)->solve(pb, budget, std::nullopt);
  EXPECT_EQ(r.result_class, ResultClass::feasible) << what << " " << solver_name << " max viol "
                                                   << r.constraints.max_violation_pct;
  // Outside the (growing) protected volume on a 0.1 s grid, i.e. also between the
  // collocation points (1 % tolerance on E at the points).
  EXPECT_GT(r.min_volume_ratio, 0.98) << what;
  // Re-check with the problem's own constraint vector.
  const Eigen::VectorXd c = pb.constraints(r.zbar);
  EXPECT_LE(c.maxCoeff(), pb.params().feasible_tolerance_pct) << what;
  EXPECT_EQ(r.constraint_vector, c) << what;  // the result carries the re-computed vector
  EXPECT_EQ(r.xi.size(), kNumVariables);
  EXPECT_EQ(pb.sample(r.zbar, 0.5).front().position_m, in.host.position_m);
  // The unresolved straight flight would have violated the volume.
  VecZ straight = VecZ::Zero();
  straight[0] = in.host.velocity_mps.norm();
  straight[1] = straight[0] * pb.params().horizon_s;
  straight[14] = pb.initial_track();
  EXPECT_LT(pb.min_volume_ratio(pb.scale(straight), 0.1), 1.0) << what;
}

TEST(PlannerSolve, SlsqpResolvesHeadOnCrossingOvertaking) {
  expect_resolved(head_on_inputs(), "slsqp", "head-on");
  expect_resolved(crossing_inputs(), "slsqp", "crossing");
  expect_resolved(overtaking_inputs(), "slsqp", "overtaking");
}

TEST(PlannerSolve, SqpResolvesHeadOnCrossingOvertaking) {
  expect_resolved(head_on_inputs(), "sqp", "head-on");
  expect_resolved(crossing_inputs(), "sqp", "crossing");
  expect_resolved(overtaking_inputs(), "sqp", "overtaking");
}

TEST(PlannerSolve, HookeJeevesResolvesHeadOn) { expect_resolved(head_on_inputs(), "hooke-jeeves", "head-on"); }

TEST(PlannerSolve, IpoptResolvesHeadOn) {
  SolverBudget b;
  b.max_iterations = 40;
  expect_resolved(head_on_inputs(), "ipopt", "head-on", b);
}

TEST(PlannerSolve, CriticalCaseIsFlagged) {
  // Intruder 120 m ahead, head-on: eq. 5.5.1 critical (tcpa ~ 0.6 s).
  PlannerCase c;
  c.inputs = make_inputs(0.0, Vec3(120.0, 0.0, 0.0), Vec3(-90.0, 0.0, 0.0));
  compute_case_geometry(c);
  EXPECT_TRUE(c.critical);
  EXPECT_NEAR(c.tcpa_s, 120.0 / 190.0, 1e-9);
  const PlanningProblem pb(c.inputs, PlannerParams{});
  for (const std::string name : {"slsqp", "sqp"}) {
    const PlanResult r = make_solver(name)->solve(pb, SolverBudget{}, std::nullopt);
    EXPECT_NE(r.result_class, ResultClass::feasible) << name;
    EXPECT_GT(r.constraints.max_obstacle_violation_pct, 0.0) << name;
  }
  // Not critical: the head-on case above.
  PlannerCase h;
  h.inputs = head_on_inputs();
  compute_case_geometry(h);
  EXPECT_FALSE(h.critical);
}

TEST(PlannerSolve, StageEvaluationsOfTable52) {
  const PlanningProblem pb(crossing_inputs(), PlannerParams{});
  const HookeJeevesParams hj;
  const PlanResult h = make_solver("hooke-jeeves")->solve(pb, SolverBudget{}, std::nullopt);
  EXPECT_GT(h.stage1_evaluations, 0);
  EXPECT_LE(h.stage1_evaluations, hj.stage1_max_evaluations + 2 * (2 * kNumVariables + 1));
  EXPECT_LE(h.stage1_evaluations, h.evaluations);
  for (const std::string name : {"sqp", "slsqp"}) {
    const PlanResult r = make_solver(name)->solve(pb, SolverBudget{}, std::nullopt);
    ASSERT_TRUE(r.feasible()) << name;
    // The initial guess of eq. 5.4.10 is infeasible here, so the first feasible
    // point comes after at least one step, and before the end.
    EXPECT_GT(pb.constraints(pb.initial_guess()).maxCoeff(), pb.params().feasible_tolerance_pct);
    EXPECT_GT(r.stage1_evaluations, 1) << name;
    EXPECT_LE(r.stage1_evaluations, r.evaluations) << name;
  }
}

TEST(PlannerSolve, RepeatedRunsAreIdentical) {
  for (const std::string& name : {std::string("slsqp"), std::string("sqp"), std::string("hooke-jeeves"),
                                  std::string("ipopt")}) {
    const PlanningProblem pb(crossing_inputs(), PlannerParams{});
    const std::unique_ptr<Solver> s = make_solver(name);
    SolverBudget budget;
    if (name == "ipopt") budget.max_iterations = 15;  // determinism only; keep the test fast
    const PlanResult a = s->solve(pb, budget, std::nullopt);
    const PlanResult b = s->solve(pb, budget, std::nullopt);
    EXPECT_EQ(a.xi, b.xi) << name;
    EXPECT_EQ(a.evaluations, b.evaluations) << name;
    EXPECT_EQ(a.result_class, b.result_class) << name;
  }
}

TEST(PlannerSolve, WarmReplanFromShiftedPlan) {
  for (const std::string name : {"slsqp", "sqp"}) {
  SCOPED_TRACE(name);
  const PlanningProblem pb(head_on_inputs(), PlannerParams{});
  const std::unique_ptr<Solver> s = make_solver(name);
  const PlanResult r = s->solve(pb, SolverBudget{}, std::nullopt);
  ASSERT_TRUE(r.feasible());
  const PlanningProblem next(advance_inputs(r, pb, 0.5), PlannerParams{});
  const Eigen::VectorXd guess = shift_plan(r, pb, next, 0.5);
  // The shifted plan ends where the old plan, extrapolated 0.5 s, ends.
  const TrajectorySample old_end = pb.sample(r.zbar, 0.5).back();
  const Vec3 end_new = next.inputs().host.position_m + Vec3(guess[1], guess[2], guess[3]);
  EXPECT_LT((end_new - (old_end.position_m + old_end.velocity_mps * 0.5)).norm(), 0.5);
  const PlanResult w = s->solve(next, SolverBudget{}, guess);
  EXPECT_TRUE(w.feasible());
  EXPECT_LE(w.evaluations, r.evaluations);
  }
}

// ---------------------------------------------------------------------------
// Case set and JSON.

TEST(PlannerCases, ShippedFileMatchesTheGenerator) {
  const std::vector<PlannerCase> file = load_case_set(default_case_set_path());
  const std::vector<PlannerCase> gen = generate_case_set();
  ASSERT_EQ(file.size(), gen.size());
  int critical = 0;
  for (size_t i = 0; i < gen.size(); ++i) {
    EXPECT_EQ(file[i].kind, gen[i].kind);
    EXPECT_LT((file[i].inputs.host.position_m - gen[i].inputs.host.position_m).norm(), 1e-9);
    EXPECT_LT((file[i].inputs.intruder.position_m - gen[i].inputs.intruder.position_m).norm(), 1e-9);
    EXPECT_LT((file[i].inputs.intruder.velocity_mps - gen[i].inputs.intruder.velocity_mps).norm(), 1e-12);
    EXPECT_EQ(file[i].critical, gen[i].critical);
    const double alt_ft = -gen[i].inputs.host.position_m.z() / units::ft;
    EXPECT_GE(alt_ft, 5000.0);
    EXPECT_LE(alt_ft, 10000.0);
    critical += gen[i].critical ? 1 : 0;
  }
  EXPECT_GE(critical, 10);  // every 20th case at least
  EXPECT_LE(critical, 40);
}

TEST(PlannerCases, PlanCaseJson) {
  const PlanningInputs in = head_on_inputs();
  nlohmann::json j{{"host",
                    {{"position_m", {in.host.position_m.x(), in.host.position_m.y(), in.host.position_m.z()}},
                     {"velocity_mps", {in.host.velocity_mps.x(), in.host.velocity_mps.y(), in.host.velocity_mps.z()}}}},
                   {"intruder",
                    {{"position_m", {in.intruder.position_m.x(), in.intruder.position_m.y(), in.intruder.position_m.z()}},
                     {"velocity_mps",
                      {in.intruder.velocity_mps.x(), in.intruder.velocity_mps.y(), in.intruder.velocity_mps.z()}}}},
                   {"solver", "slsqp"}};
  const nlohmann::json out = nlohmann::json::parse(plan_case_json(j.dump()));
  EXPECT_EQ(out.at("class"), "feasible");
  EXPECT_EQ(out.at("xi").size(), 15u);
  EXPECT_EQ(out.at("trajectory").size(), 61u);  // 0.5 s samples over 30 s
  EXPECT_EQ(out.at("constraint_vector_pct").size(), 17u * 31u + 1u);
  EXPECT_EQ(out.at("solver"), "slsqp");  // as asked
  nlohmann::json no_solver = j;
  no_solver.erase("solver");
  EXPECT_EQ(nlohmann::json::parse(plan_case_json(no_solver.dump())).at("solver"), "sqp");  // the default
  EXPECT_GE(out.at("worst_constraint").at("row").get<int>(), 0);
  EXPECT_FALSE(out.at("critical").get<bool>());
  EXPECT_THROW(plan_case_json("{\"host\": 1}"), std::invalid_argument);
  EXPECT_THROW(plan_case_json("not json"), std::invalid_argument);
  j["solver"] = "simplex";
  EXPECT_THROW(plan_case_json(j.dump()), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// The improved logic's extra rows ("+pathrate", "+between"): off in the
// thesis's NLP (17 N + 1 rows), appended after the final range rate when on.

VecZ straight_level_z(const PlanningProblem& pb, double speed_mps) {
  VecZ z = VecZ::Zero();
  z[0] = speed_mps;
  z[1] = speed_mps * pb.params().horizon_s;
  z[14] = pb.initial_track();
  return z;
}

TEST(PlannerExtraRows, CountsAndOrder) {
  const PlanningInputs in = head_on_inputs();
  PlannerParams p;
  EXPECT_EQ(PlanningProblem(in, p).num_constraints(), 17 * 31 + 1);
  p.flight_path_rate_max_rad_s = 0.582 * units::deg;
  EXPECT_EQ(PlanningProblem(in, p).num_constraints(), 17 * 31 + 1 + 2 * 30);
  p.obstacle_substeps = 4;
  const PlanningProblem pb(in, p);
  EXPECT_EQ(pb.num_constraints(), 17 * 31 + 1 + 2 * 30 + 4 * 30);
  EXPECT_EQ(pb.final_row(), 17 * 31);
  EXPECT_TRUE(pb.is_obstacle_row(pb.final_row()));
  EXPECT_TRUE(pb.is_obstacle_row(kObstacle + 17 * 3));
  EXPECT_FALSE(pb.is_obstacle_row(pb.final_row() + 1));                    // flight path rate max, point 1
  EXPECT_TRUE(pb.is_obstacle_row(pb.final_row() + 1 + 60));                // first substep row
  EXPECT_EQ(pb.row_name(pb.final_row() + 1), "flight path rate max at point 1");
  EXPECT_EQ(pb.row_name(pb.final_row() + 60), "flight path rate min at point 30");
  EXPECT_EQ(pb.row_name(pb.final_row()), "final range rate");
  EXPECT_NE(pb.row_name(pb.final_row() + 61).find("between points 0 and 1"), std::string::npos);
  // The thesis's rows are the same numbers with or without the extra rows.
  const VecZ zb = pb.initial_guess();
  const Eigen::VectorXd c_extra = pb.constraints(zb);
  const Eigen::VectorXd c_thesis = PlanningProblem(in, PlannerParams{}).constraints(zb);
  EXPECT_EQ(c_extra.head(17 * 31 + 1), c_thesis);
  PlannerParams bad;
  bad.obstacle_substeps = 21;
  ASSERT_FALSE(bad.validate().empty());
  EXPECT_NE(bad.validate().front().find("obstacle_substeps"), std::string::npos);
}

TEST(PlannerExtraRows, FlightPathRateRowsAreTheRateAgainstItsLimit) {
  PlannerParams p;
  const double limit = 0.582 * units::deg;
  p.flight_path_rate_max_rad_s = limit;
  const PlanningProblem pb(make_inputs(0.0, Vec3(-20000.0, 0.0, 0.0), Vec3(-50.0, 0.0, 0.0)), p);
  // Level and straight: gamma-dot = 0, each row -100 % (eq. 5.4.12-5.4.13).
  const Eigen::VectorXd level = pb.constraints(pb.scale(straight_level_z(pb, 100.0)));
  for (int k = pb.final_row() + 1; k < pb.num_constraints(); ++k) EXPECT_NEAR(level[k], -100.0, 1e-9) << k;
  // A 150 m climb over the horizon: the rows are (gamma-dot - L) / L and
  // (-L - gamma-dot) / L in percent, gamma-dot from the sampled flight path.
  VecZ climb = straight_level_z(pb, 100.0);
  climb[3] = -150.0;
  const VecZ zb = pb.scale(climb);
  const Eigen::VectorXd c = pb.constraints(zb);
  const double h = 1e-3;
  const std::vector<TrajectorySample> fine = pb.sample(zb, h);
  double max_rate = 0.0;
  for (int i = 1; i < pb.num_points(); ++i) {
    const auto at = static_cast<std::size_t>(std::lround(pb.collocation_time_s(i) / h));
    const std::size_t lo = at - 1, hi = std::min(at + 1, fine.size() - 1);
    const double rate = (fine[hi].flight_path_rad - fine[lo].flight_path_rad) / ((hi - lo) * h);
    max_rate = std::max(max_rate, std::fabs(rate));
    const int row = pb.final_row() + 1 + 2 * (i - 1);
    EXPECT_NEAR(c[row], (rate - limit) * 100.0 / limit, 0.5) << "point " << i;
    EXPECT_NEAR(c[row + 1], (-limit - rate) * 100.0 / limit, 0.5) << "point " << i;
  }
  ASSERT_GT(max_rate, limit);  // this climb is too abrupt for the host
  const ConstraintSummary s = pb.summarize(c);
  EXPECT_GT(s.max_performance_violation_pct, 0.0);
  EXPECT_LE(s.max_obstacle_violation_pct, 0.0);
  // The thesis's rows do not see it: they are the same numbers without the extra rows.
  const PlanningProblem thesis(pb.inputs(), PlannerParams{});
  EXPECT_EQ(c.head(pb.final_row() + 1), thesis.constraints(zb));
}

TEST(PlannerExtraRows, SubstepRowsSeeAPassBetweenTwoPoints) {
  // A fast intruder crosses the host's straight path at t = 10.5 s, half-way
  // between two collocation points: 400 m to either side at 10 s and 11 s
  // (outside the volume's a ~ 275 m there), on the host at 10.5 s.
  const double track = 0.5, t_cross = 10.5;
  const Vec3 iv = ned_velocity(800.0, track + std::numbers::pi / 2, 0.0);
  const Vec3 rel = ned_velocity(100.0, track, 0.0) * t_cross - iv * t_cross;
  const PlanningInputs in = make_inputs(track, rel, iv);
  const PlanningProblem thesis(in, PlannerParams{});
  const VecZ zb = thesis.scale(straight_level_z(thesis, 100.0));
  EXPECT_LE(thesis.constraints(zb).maxCoeff(), 0.0);   // the collocation points see nothing
  EXPECT_LT(thesis.min_volume_ratio(zb, 0.05), 0.2);   // yet it flies through the volume
  PlannerParams p;
  p.obstacle_substeps = 4;
  const PlanningProblem dense(in, p);
  const Eigen::VectorXd c = dense.constraints(zb);
  int worst = 0;
  c.maxCoeff(&worst);
  EXPECT_GT(c[worst], 0.0);
  EXPECT_TRUE(dense.is_obstacle_row(worst));
  EXPECT_NE(dense.row_name(worst).find("between points 10 and 11"), std::string::npos) << dense.row_name(worst);
  EXPECT_GT(dense.summarize(c).max_obstacle_violation_pct, 0.0);
  EXPECT_EQ(dense.classify(dense.summarize(c)), ResultClass::infeasible_obstacle);
}

TEST(PlannerExtraRows, SolvedPlansKeepTheExtraRows) {
  PlannerParams p;
  p.flight_path_rate_max_rad_s = 0.582 * units::deg;
  p.obstacle_substeps = 4;
  for (const auto& [in, what] : {std::pair{head_on_inputs(), "head-on"}, {crossing_inputs(), "crossing"}}) {
    const PlanningProblem pb(in, p);
    const PlanResult r = make_solver("sqp")->solve(pb, {}, std::nullopt);
    ASSERT_EQ(r.result_class, ResultClass::feasible) << what << " " << pb.row_name(r.constraints.worst_index);
    EXPECT_EQ(r.constraint_vector.size(), pb.num_constraints());
    EXPECT_GT(r.min_volume_ratio, 0.995) << what;  // on a 0.1 s grid, not only at the points
  }
}

}  // namespace
}  // namespace cafarm::planner
