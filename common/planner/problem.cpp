#include "planner/problem.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/isa.hpp"
#include "core/validation.hpp"

namespace cafarm::planner {

VolumeAxes protected_volume_axes(const PlannerParams& p, double t_s) {
  // Written so that zero margins and offset give eq. 5.2.9-5.2.11 bit for bit:
  // a = (lambda sqrt(2) R) g^(t/tau).
  const double growth = std::pow(p.growth_factor, (t_s + p.volume_growth_offset_s) / p.growth_time_constant_s);
  const double r = p.separation_horizontal_m + p.volume_margin_horizontal_m + p.volume_margin_rate_mps * t_s;
  const double t_a = std::min(t_s, p.volume_margin_accel_time_max_s);
  const double h = p.separation_vertical_m + p.volume_margin_vertical_m + p.volume_margin_rate_mps * t_s +
                   0.5 * p.volume_margin_vertical_accel_mps2 * t_a * t_a;
  return VolumeAxes{p.volume_scale * std::sqrt(2.0) * r * growth, p.volume_scale * std::sqrt(2.0) * h * growth};
}

const std::vector<std::string>& cost_term_names() {
  static const std::vector<std::string> names = {"route", "converging", "invisibility", "track",
                                                 "flight_path", "accel_north", "accel_east", "accel_down"};
  return names;
}

const params::Registry<PlannerParams>& planner_registry() {
  using namespace params;
  static const Registry<PlannerParams> r = [] {
    Registry<PlannerParams> g;
    auto num = [&g](const char* key, const char* member, auto access, Decl d) { g.number(key, member, access, d); };
    num("horizon_s", "horizon_s", [](auto& p) -> auto& { return p.horizon_s; },
        {.unit = unit::s, .lo = 1, .hi = 300, .doc = "t_f: planning horizon", .ref = "§5.2.1"});
    g.integer("collocation_points", "collocation_points", [](auto& p) -> auto& { return p.collocation_points; },
              {.lo = 3, .hi = 1000, .doc = "N: uniform collocation points over the horizon", .ref = "eq. 5.3.22"});
    num("mass_kg", "mass_kg", [](auto& p) -> auto& { return p.mass_kg; },
        {.unit = unit::kg, .lo = 1, .hi = 1e6, .doc = "m: planning model mass", .ref = "Table B.1"});
    num("wing_area_m2", "wing_area_m2", [](auto& p) -> auto& { return p.wing_area_m2; },
        {.unit = unit::m2, .lo = 0.1, .hi = 1e4, .doc = "S: wing area", .ref = "Table B.1"});
    num("cd0", "cd0", [](auto& p) -> auto& { return p.cd0; },
        {.lo = 0, .hi = 1, .doc = "C_D0: zero-lift drag coefficient (BADA JS32 cruise)", .ref = "Table B.1"});
    num("k_induced", "k_induced", [](auto& p) -> auto& { return p.k_induced; },
        {.lo = 0, .hi = 1, .doc = "k = C_D2: induced drag factor", .ref = "Table B.1"});
    num("ctc1_W", "ctc1_W", [](auto& p) -> auto& { return p.ctc1_W; },
        {.unit = unit::W, .lo = 1, .hi = 1e9, .doc = "C_Tc1: turboprop thrust coefficient", .ref = "eq. 3.4.3, Table B.1"});
    num("ctc2_m", "ctc2_m", [](auto& p) -> auto& { return p.ctc2_m; },
        {.unit = unit::m, .lo = 1000, .hi = 1e6, .doc = "C_Tc2: thrust altitude coefficient", .ref = "eq. 3.4.3"});
    num("ctc3_N", "ctc3_N", [](auto& p) -> auto& { return p.ctc3_N; },
        {.unit = unit::N, .lo = -1e7, .hi = 1e7, .doc = "C_Tc3: thrust offset", .ref = "eq. 3.4.3"});
    num("ctcr", "ctcr", [](auto& p) -> auto& { return p.ctcr; },
        {.lo = 0.01, .hi = 2, .doc = "C_Tcr: max cruise thrust factor", .ref = "Table B.1 (BADA)"});
    num("cl0", "cl0", [](auto& p) -> auto& { return p.cl0; },
        {.lo = -2, .hi = 2, .doc = "C_L0: zero-incidence lift coefficient (estimate)", .ref = "Table B.1"});
    num("cl_alpha_per_rad", "cl_alpha_per_rad", [](auto& p) -> auto& { return p.cl_alpha_per_rad; },
        {.unit = unit::per_rad, .lo = 0.1, .hi = 20, .doc = "C_L_alpha: lift slope (estimate)", .ref = "Table B.1"});
    num("alpha_max_deg", "alpha_max_rad", [](auto& p) -> auto& { return p.alpha_max_rad; },
        {.unit = unit::deg, .lo = 0, .hi = 34, .doc = "alpha_max: gives n_z,max", .ref = "Remark 5.1, Table B.1"});
    num("alpha_min_deg", "alpha_min_rad", [](auto& p) -> auto& { return p.alpha_min_rad; },
        {.unit = unit::deg, .lo = -34, .hi = 34, .doc = "alpha_min (<= alpha_max_deg): gives n_z,min", .ref = "Table B.1"});
    num("load_factor_structural", "load_factor_structural", [](auto& p) -> auto& { return p.load_factor_structural; },
        {.lo = 1, .hi = 10, .doc = "n_max^str: structural load factor limit", .ref = "Table B.1"});
    num("throttle_min", "throttle_min", [](auto& p) -> auto& { return p.throttle_min; },
        {.lo = 0, .hi = 2, .doc = "lowest throttle (<= throttle_max)", .ref = "eq. 3.4.6"});
    num("throttle_max", "throttle_max", [](auto& p) -> auto& { return p.throttle_max; },
        {.lo = 0, .hi = 2, .doc = "highest throttle", .ref = "eq. 3.4.6"});
    num("bank_max_deg", "bank_max_rad", [](auto& p) -> auto& { return p.bank_max_rad; },
        {.unit = unit::deg, .lo = 0.5, .hi = 85, .doc = "mu_max = -mu_min", .ref = "eq. 5.2.5, Table B.1"});
    num("bank_rate_max_deg_s", "bank_rate_max_rad_s", [](auto& p) -> auto& { return p.bank_rate_max_rad_s; },
        {.unit = unit::deg_s, .lo = 0.05, .hi = 110, .doc = "mu-dot_max", .ref = "eq. 5.2.7, Table B.1"});
    num("speed_min_mps", "speed_min_mps", [](auto& p) -> auto& { return p.speed_min_mps; },
        {.unit = unit::mps, .lo = 1, .hi = 400, .doc = "V_a,min for CR (< speed_max_mps)", .ref = "Table B.1"});
    num("speed_max_mps", "speed_max_mps", [](auto& p) -> auto& { return p.speed_max_mps; },
        {.unit = unit::mps, .lo = 1, .hi = 400, .doc = "V_a,max for CR", .ref = "Table B.1"});
    num("vertical_speed_max_ft_min", "vertical_speed_max_mps", [](auto& p) -> auto& { return p.vertical_speed_max_mps; },
        {.unit = unit::ft_min, .lo = 2, .hi = 19685, .doc = "V_V,max for CR = -V_V,min", .ref = "Table B.1"});
    num("speed_rate_max_ft_s2", "speed_rate_max_mps2", [](auto& p) -> auto& { return p.speed_rate_max_mps2; },
        {.unit = unit::ft_s2, .lo = 0.01, .hi = 65, .doc = "V-dot_max = -V-dot_min (open)", .ref = "Table 3.7"});
    num("altitude_min_ft", "altitude_min_m", [](auto& p) -> auto& { return p.altitude_min_m; },
        {.unit = unit::ft, .lo = -2000, .hi = 65000, .doc = "lowest planned altitude (open)", .ref = "eq. 3.4.7"});
    num("altitude_max_ft", "altitude_max_m", [](auto& p) -> auto& { return p.altitude_max_m; },
        {.unit = unit::ft, .lo = 0, .hi = 65000, .doc = "h_max (> altitude_min_ft + 1 m)", .ref = "Table B.1"});
    num("separation_horizontal_ft", "separation_horizontal_m", [](auto& p) -> auto& { return p.separation_horizontal_m; },
        {.unit = unit::ft, .lo = 1, .hi = 3e5, .doc = "R: horizontal semi-axis of the protected volume", .ref = "eq. 5.2.9, Table C.1"});
    num("separation_vertical_ft", "separation_vertical_m", [](auto& p) -> auto& { return p.separation_vertical_m; },
        {.unit = unit::ft, .lo = 1, .hi = 3e5, .doc = "H: vertical semi-axis of the protected volume", .ref = "eq. 5.2.9, Table C.1"});
    num("volume_scale", "volume_scale", [](auto& p) -> auto& { return p.volume_scale; },
        {.lo = 0.01, .hi = 100, .doc = "lambda: scale of the protected volume", .ref = "eq. 5.2.10, Table C.1"});
    num("growth_factor", "growth_factor", [](auto& p) -> auto& { return p.growth_factor; },
        {.lo = 1, .hi = 100, .doc = "g: growth of the volume per tau", .ref = "eq. 5.2.11, Table C.1"});
    num("growth_time_constant_s", "growth_time_constant_s", [](auto& p) -> auto& { return p.growth_time_constant_s; },
        {.unit = unit::s, .lo = 0.1, .hi = 1e4, .doc = "tau: growth time constant", .ref = "eq. 5.2.11, Table C.1"});
    num("volume_margin_horizontal_m", "volume_margin_horizontal_m",
        [](auto& p) -> auto& { return p.volume_margin_horizontal_m; },
        {.unit = unit::m, .lo = 0, .hi = 1e5, .doc = "margin added to R (the TPX error budget sets it per update)", .ref = "§5.2.2"});
    num("volume_margin_vertical_m", "volume_margin_vertical_m", [](auto& p) -> auto& { return p.volume_margin_vertical_m; },
        {.unit = unit::m, .lo = 0, .hi = 1e5, .doc = "margin added to H (the TPX error budget sets it per update)", .ref = "§5.2.2"});
    num("volume_margin_rate_mps", "volume_margin_rate_mps", [](auto& p) -> auto& { return p.volume_margin_rate_mps; },
        {.unit = unit::mps, .lo = 0, .hi = 1e3, .doc = "margin added to R and H per s of prediction", .ref = "§5.2.2"});
    num("volume_growth_offset_s", "volume_growth_offset_s", [](auto& p) -> auto& { return p.volume_growth_offset_s; },
        {.unit = unit::s, .lo = 0, .hi = 1e4, .doc = "time already elapsed in the conflict, in the growth", .ref = "§5.2.2"});
    num("volume_margin_vertical_accel_mps2", "volume_margin_vertical_accel_mps2",
        [](auto& p) -> auto& { return p.volume_margin_vertical_accel_mps2; },
        {.unit = unit::mps2, .lo = 0, .hi = 100, .doc = "a_V: H grows by a_V min(t, t_a)^2 / 2", .ref = "not in the thesis"});
    num("volume_margin_accel_time_max_s", "volume_margin_accel_time_max_s",
        [](auto& p) -> auto& { return p.volume_margin_accel_time_max_s; },
        {.unit = unit::s, .lo = 0, .hi = 1e4, .doc = "t_a: longest time a_V acts", .ref = "not in the thesis"});
    num("for_range_nm", "for_range_m", [](auto& p) -> auto& { return p.for_range_m; },
        {.unit = unit::nm, .lo = 0, .hi = 1000, .lo_open = true, .doc = "FOR range of the invisibility cost L3", .ref = "eq. 5.2.28, Table 3.8"});
    num("for_azimuth_deg", "for_azimuth_rad", [](auto& p) -> auto& { return p.for_azimuth_rad; },
        {.unit = unit::deg, .lo = 0, .hi = 180, .lo_open = true, .doc = "FOR azimuth limit of L3", .ref = "eq. 5.2.28, Table 3.8"});
    num("for_elevation_deg", "for_elevation_rad", [](auto& p) -> auto& { return p.for_elevation_rad; },
        {.unit = unit::deg, .lo = 0, .hi = 90, .lo_open = true, .doc = "FOR elevation limit of L3", .ref = "eq. 5.2.28, Table 3.8"});
    num("flight_path_rate_max_deg_s", "flight_path_rate_max_rad_s", [](auto& p) -> auto& { return p.flight_path_rate_max_rad_s; },
        {.unit = unit::deg_s, .lo = 0, .hi = 57.3, .doc = "bound on the flight-path rate gamma-dot at points 1..N-1; 0 = no rows (+pathrate)", .ref = "not in the thesis"});
    g.integer("obstacle_substeps", "obstacle_substeps", [](auto& p) -> auto& { return p.obstacle_substeps; },
              {.lo = 0, .hi = 20, .doc = "obstacle rows inside each interval; 0 = eq. 5.2.8 at the points only (+between)", .ref = "not in the thesis"});
    num("final_azimuth_max_deg", "final_azimuth_max_rad", [](auto& p) -> auto& { return p.final_azimuth_max_rad; },
        {.unit = unit::deg, .lo = 0.5, .hi = 180, .doc = "Phi_pf,max: final point azimuth bound", .ref = "eq. 5.4.3, Table C.1"});
    num("jerk_max_mps3", "jerk_max_mps3", [](auto& p) -> auto& { return p.jerk_max_mps3; },
        {.unit = unit::mps3, .lo = 1e-3, .hi = 1e4, .doc = "jerk bound (Table C.1 prints m^4/s)", .ref = "eq. 5.4.7, Table C.1"});
    num("track_change_max_deg", "track_change_max_rad", [](auto& p) -> auto& { return p.track_change_max_rad; },
        {.unit = unit::deg, .lo = 0.5, .hi = 180, .doc = "Delta chi: largest track change", .ref = "eq. 5.4.5, Table C.1"});
    num("final_accel_long_max_mps2", "final_accel_long_max_mps2", [](auto& p) -> auto& { return p.final_accel_long_max_mps2; },
        {.unit = unit::mps2, .lo = 1e-3, .hi = 100, .doc = "a_max^long: final longitudinal acceleration bound (open)", .ref = "eq. 5.4.9"});
    num("final_accel_norm_max_mps2", "final_accel_norm_max_mps2", [](auto& p) -> auto& { return p.final_accel_norm_max_mps2; },
        {.unit = unit::mps2, .lo = 1e-3, .hi = 100, .doc = "a_max^norm: final normal acceleration bound (open)", .ref = "eq. 5.4.9"});
    static const Unit scale_units[kNumCostTerms] = {unit::m2s, unit::m, unit::s, unit::deg, unit::deg,
                                                   unit::mps2, unit::mps2, unit::mps2};
    static const char* scale_suffix[kNumCostTerms] = {"_m2s", "_m", "_s", "_deg", "_deg", "_mps2", "_mps2", "_mps2"};
    for (int k = 0; k < kNumCostTerms; ++k) {
      const std::string name = cost_term_names()[static_cast<std::size_t>(k)];
      g.number("cost_weights." + name, "cost_weights." + name,
               [k](auto& p) -> auto& { return p.cost_weights[static_cast<std::size_t>(k)]; },
               {.lo = 0, .hi = 1, .doc = "w_i: weight of this cost component", .ref = "eq. 5.4.14, Figure 5.7"});
    }
    for (int k = 0; k < kNumCostTerms; ++k) {
      const std::string name = cost_term_names()[static_cast<std::size_t>(k)];
      g.number("cost_scales." + name + scale_suffix[k], "cost_scales." + name,
               [k](auto& p) -> auto& { return p.cost_scales[static_cast<std::size_t>(k)]; },
               {.unit = scale_units[k], .lo = 0, .hi = 1e12, .lo_open = true,
                .doc = "normalisation of this cost component (open)", .ref = "eq. 5.4.15"});
    }
    num("smooth_abs_eps", "smooth_abs_eps", [](auto& p) -> auto& { return p.smooth_abs_eps; },
        {.lo = 1e-12, .hi = 1, .doc = "|x| ~ sqrt(x^2 + eps^2) - eps, so gradients exist (open)", .ref = "eq. 5.4.14"});
    num("penalty_rho", "penalty_rho", [](auto& p) -> auto& { return p.penalty_rho; },
        {.lo = 0, .hi = 1e12, .doc = "rho: stage-2 penalty factor (open)", .ref = "eq. 5.4.21"});
    num("penalty_kappa", "penalty_kappa", [](auto& p) -> auto& { return p.penalty_kappa; },
        {.lo = 0, .hi = 1e6, .doc = "kappa: stage-2 penalty exponent (open)", .ref = "eq. 5.4.21"});
    num("feasible_tolerance_pct", "feasible_tolerance_pct", [](auto& p) -> auto& { return p.feasible_tolerance_pct; },
        {.unit = unit::pct, .lo = 0, .hi = 1e6, .doc = "largest violation of a feasible plan (<= acceptable_tolerance_pct)", .ref = "Table 5.3"});
    num("acceptable_tolerance_pct", "acceptable_tolerance_pct", [](auto& p) -> auto& { return p.acceptable_tolerance_pct; },
        {.unit = unit::pct, .lo = 0, .hi = 1e6, .doc = "largest violation of an acceptable plan", .ref = "Table 5.3"});
    return g;
  }();
  return r;
}

std::vector<std::string> PlannerParams::validate() const {
  std::vector<std::string> e = planner_registry().validate(*this);
  for (std::string& m : relation_errors()) e.push_back(std::move(m));
  return e;
}

std::vector<std::string> PlannerParams::relation_errors() const {
  std::vector<std::string> e;
  check(e, alpha_min_rad <= alpha_max_rad, "alpha_min_deg: allowed <= alpha_max_deg");
  check(e, throttle_min <= throttle_max, "throttle_min: allowed <= throttle_max");
  check(e, speed_min_mps < speed_max_mps, "speed_min_mps: allowed < speed_max_mps");
  check(e, altitude_max_m >= altitude_min_m + 1.0, "altitude_max_ft: allowed > altitude_min_ft + 1 m");
  check(e, feasible_tolerance_pct <= acceptable_tolerance_pct,
        "feasible_tolerance_pct: allowed <= acceptable_tolerance_pct");
  return e;
}

const params::Registry<HookeJeevesParams>& hooke_jeeves_registry() {
  using namespace params;
  static const Registry<HookeJeevesParams> r = [] {
    Registry<HookeJeevesParams> g;
    g.number("step_base", "step_base", [](auto& p) -> auto& { return p.step_base; },
             {.lo = 1.0001, .hi = 100, .doc = "h_i = step_base^-i", .ref = "Algorithm C.1, Table C.1"})
        .integer("step_count", "step_count", [](auto& p) -> auto& { return p.step_count; },
                 {.lo = 1, .hi = 1000, .doc = "number of step sizes i = 0 .. count-1", .ref = "Table C.1"});
    for (int k = 0; k < kNumVariables; ++k) {
      const std::string name = "directions." + std::to_string(k);
      g.number(name, name, [k](auto& p) -> auto& { return p.directions[static_cast<std::size_t>(k)]; },
               {.lo = 1e-12, .hi = 10, .doc = "V: search direction of this scaled variable", .ref = "§C.2"});
    }
    g.number("objective_tolerance", "objective_tolerance", [](auto& p) -> auto& { return p.objective_tolerance; },
             {.lo = 0, .hi = 1e6, .doc = "epsilon_f: stop when the objective improves less", .ref = "Table C.1"})
        .number("objective_target", "objective_target", [](auto& p) -> auto& { return p.objective_target; },
                {.lo = -1e12, .hi = 1e12, .doc = "f_tar: stop when the objective reaches it", .ref = "Table C.1"})
        .integer("stage1_max_evaluations", "stage1_max_evaluations", [](auto& p) -> auto& { return p.stage1_max_evaluations; },
                 {.lo = 1, .hi = 1e8, .doc = "evaluation budget of stage 1", .ref = "Table C.1, §5.5"})
        .integer("stage2_max_evaluations", "stage2_max_evaluations", [](auto& p) -> auto& { return p.stage2_max_evaluations; },
                 {.lo = 0, .hi = 1e8, .doc = "evaluation budget of stage 2", .ref = "§5.5"});
    return g;
  }();
  return r;
}

std::vector<std::string> HookeJeevesParams::validate() const { return hooke_jeeves_registry().validate(*this); }

std::string to_string(ResultClass c) {
  switch (c) {
    case ResultClass::feasible: return "feasible";
    case ResultClass::acceptable: return "acceptable";
    case ResultClass::infeasible_obstacle: return "infeasible_obstacle";
    case ResultClass::infeasible_performance: return "infeasible_performance";
    case ResultClass::both_infeasible: return "both_infeasible";
  }
  return "unknown";
}

HostPlanState steady_host_state(const Vec3& position_m, const Vec3& velocity_mps, double bank_rad) {
  HostPlanState h;
  h.position_m = position_m;
  h.velocity_mps = velocity_mps;
  h.airspeed_mps = velocity_mps.norm();
  const double vh = std::hypot(velocity_mps.x(), velocity_mps.y());
  const double chi_dot = vh > 1e-6 ? units::g0 * std::tan(bank_rad) / vh : 0.0;
  h.acceleration_mps2 = Vec3(-chi_dot * velocity_mps.y(), chi_dot * velocity_mps.x(), 0.0);
  return h;
}

Route straight_route(const HostPlanState& host) { return Route{host.position_m, host.velocity_mps}; }

namespace {
double qs_over_mg(const PlannerParams& p, double altitude_m, double airspeed_mps) {
  const double rho = isa_density(altitude_m);
  return 0.5 * rho * airspeed_mps * airspeed_mps * p.wing_area_m2 / (p.mass_kg * units::g0);
}
}  // namespace

double load_factor_max(const PlannerParams& p, double altitude_m, double airspeed_mps) {
  return std::min(p.load_factor_structural,
                  qs_over_mg(p, altitude_m, airspeed_mps) * (p.cl0 + p.cl_alpha_per_rad * p.alpha_max_rad));
}

double load_factor_min(const PlannerParams& p, double altitude_m, double airspeed_mps) {
  return qs_over_mg(p, altitude_m, airspeed_mps) * (p.cl0 + p.cl_alpha_per_rad * p.alpha_min_rad);
}

PlanningProblem::PlanningProblem(const PlanningInputs& inputs, const PlannerParams& params)
    : inputs_(inputs), params_(params) {
  const PlannerParams& P = params_;
  const HostPlanState& host = inputs_.host;
  const double h0 = -host.position_m.z();
  const double V0 = std::max(host.airspeed_mps, 1.0);
  rho0_ = isa_density(h0);
  model_.g = units::g0;
  // eq. 5.2.4c-e, frozen at (h0, V0).
  model_.c1 = P.ctcr * (P.ctc1_W / V0 * (1.0 - h0 / P.ctc2_m) + P.ctc3_N) / P.mass_kg;
  model_.c2 = P.wing_area_m2 * rho0_ * P.cd0 / (2.0 * P.mass_kg);
  model_.c3 = 2.0 * P.mass_kg * model_.g * model_.g * P.k_induced / (rho0_ * P.wing_area_m2);
  nz_max_ = planner::load_factor_max(P, h0, V0);
  nz_min_ = planner::load_factor_min(P, h0, V0);

  vel0_ = host.velocity_mps;
  acc0_ = host.acceleration_mps2;
  v0_ = vel0_.norm();
  chi0_ = std::atan2(vel0_.y(), vel0_.x());
  gamma0_ = -std::atan2(vel0_.z(), std::hypot(vel0_.x(), vel0_.y()));
  intr_p0_ = inputs_.intruder.position_m - host.position_m;
  intr_v_ = inputs_.intruder.velocity_mps;
  route_p0_ = inputs_.route.point_m - host.position_m;
  route_v_ = inputs_.route.velocity_mps;
  const Vec3& rv = route_v_;
  if (rv.norm() > 1e-6) {
    chi_route_ = chi0_ + wrap_pi(std::atan2(rv.y(), rv.x()) - chi0_);
    gamma_route_ = -std::atan2(rv.z(), std::hypot(rv.x(), rv.y()));
  } else {
    chi_route_ = chi0_;
    gamma_route_ = 0.0;
  }
  down_max_ = h0 - P.altitude_min_m;  // p3 <= h0 - h_min
  down_min_ = h0 - P.altitude_max_m;  // p3 >= h0 - h_max

  const int n = P.collocation_points;
  t_.resize(n);
  inv_a2_.resize(n);
  inv_b2_.resize(n);
  for (int i = 0; i < n; ++i) {
    t_[i] = P.horizon_s * i / (n - 1);  // eq. 5.3.22
    const VolumeAxes axes = protected_volume_axes(P, t_[i]);
    inv_a2_[i] = 1.0 / std::pow(axes.horizontal_m, 2);
    inv_b2_[i] = 1.0 / std::pow(axes.vertical_m, 2);
  }
  const int substeps = P.obstacle_substeps;
  for (int i = 0; i + 1 < n && substeps > 0; ++i) {
    for (int k = 1; k <= substeps; ++k) {
      const double t = t_[i] + (t_[i + 1] - t_[i]) * k / (substeps + 1);
      const VolumeAxes axes = protected_volume_axes(P, t);
      sub_t_.push_back(t);
      sub_inv_a2_.push_back(1.0 / std::pow(axes.horizontal_m, 2));
      sub_inv_b2_.push_back(1.0 / std::pow(axes.vertical_m, 2));
    }
  }

  // Reduced solution space (eq. 5.4.1-5.4.9).
  const double tf = P.horizon_s;
  const double vs = P.vertical_speed_max_mps;
  double vf_max = P.speed_max_mps;
  const double sg = std::sin(gamma_route_);
  if (sg > 1e-9) vf_max = std::min(vf_max, vs / sg);    // -p3dot_min / sin(gamma_rou)
  if (sg < -1e-9) vf_max = std::min(vf_max, -vs / sg);  // -p3dot_max / sin(gamma_rou)
  vf_max = std::max(vf_max, P.speed_min_mps + 1e-3);
  const double gmax = std::asin(std::min(1.0, vs / P.speed_min_mps));
  lo_ << P.speed_min_mps, P.speed_min_mps * tf / 10.0, -P.final_azimuth_max_rad, -vs * tf, -P.jerk_max_mps3,
      -P.jerk_max_mps3, -P.jerk_max_mps3, -P.jerk_max_mps3, -P.jerk_max_mps3, -P.jerk_max_mps3,
      -P.final_accel_long_max_mps2, -P.final_accel_long_max_mps2, -P.final_accel_norm_max_mps2, -gmax,
      chi0_ - P.track_change_max_rad;
  hi_ << vf_max, P.speed_max_mps * tf, P.final_azimuth_max_rad, vs * tf, P.jerk_max_mps3, P.jerk_max_mps3,
      P.jerk_max_mps3, P.jerk_max_mps3, P.jerk_max_mps3, P.jerk_max_mps3, P.final_accel_long_max_mps2,
      P.final_accel_long_max_mps2, P.final_accel_norm_max_mps2, gmax, chi0_ + P.track_change_max_rad;
}

VecZ PlanningProblem::scale(const VecZ& z) const {
  VecZ r;
  for (int i = 0; i < kNumVariables; ++i) r[i] = 2.0 * (z[i] - hi_[i]) / (hi_[i] - lo_[i]) + 1.0;  // eq. 5.4.11
  return r;
}

VecZ PlanningProblem::unscale(const VecZ& zbar) const {
  VecZ r;
  for (int i = 0; i < kNumVariables; ++i) r[i] = lo_[i] + (zbar[i] + 1.0) * (0.5 * (hi_[i] - lo_[i]));
  return r;
}

Eigen::VectorXd PlanningProblem::xi_from_z(const VecZ& z) const {
  Eigen::VectorXd xi(kNumVariables);
  xi = z;
  xi[1] = z[1] * std::cos(z[2] + chi0_);
  xi[2] = z[1] * std::sin(z[2] + chi0_);
  return xi;
}

VecZ PlanningProblem::z_from_xi(const Eigen::VectorXd& xi) const {
  VecZ z = xi.head<kNumVariables>();
  z[1] = std::hypot(xi[1], xi[2]);
  z[2] = wrap_pi(std::atan2(xi[2], xi[1]) - chi0_);
  z[14] = chi0_ + wrap_pi(xi[14] - chi0_);
  return z;
}

VecZ PlanningProblem::zbar_from_xi(const Eigen::VectorXd& xi) const {
  VecZ zb = scale(z_from_xi(xi));
  for (int i = 0; i < kNumVariables; ++i) zb[i] = std::clamp(zb[i], -1.0, 1.0);
  return zb;
}

VecZ PlanningProblem::initial_guess() const {
  // eq. 5.4.10: mid final speed, final position at half its maximum with the
  // azimuth at half its maximum (the bias to a right turn), jerks and final
  // accelerations zero, final angles those of the route.
  VecZ z = VecZ::Zero();
  z[0] = 0.5 * (hi_[0] - lo_[0]) + lo_[0];
  z[1] = 0.5 * hi_[1];
  z[2] = 0.5 * params_.final_azimuth_max_rad;
  z[3] = 0.0;
  z[13] = std::clamp(gamma_route_, lo_[13], hi_[13]);
  z[14] = std::clamp(chi_route_, lo_[14], hi_[14]);
  VecZ zb = scale(z);
  for (int i = 0; i < kNumVariables; ++i) zb[i] = std::clamp(zb[i], -1.0, 1.0);
  return zb;
}

Eigen::VectorXd PlanningProblem::constraints(const VecZ& zbar) const {
  Eigen::VectorXd c(num_constraints());
  evaluate<double>(zbar.data(), c.data(), nullptr);
  return c;
}

double PlanningProblem::cost(const VecZ& zbar) const {
  Eigen::VectorXd c(num_constraints());
  double terms[kNumCostTerms];
  return evaluate<double>(zbar.data(), c.data(), terms);
}

std::array<double, kNumCostTerms> PlanningProblem::cost_terms(const VecZ& zbar) const {
  Eigen::VectorXd c(num_constraints());
  std::array<double, kNumCostTerms> terms{};
  evaluate<double>(zbar.data(), c.data(), terms.data());
  return terms;
}

ConstraintSummary PlanningProblem::summarize(const Eigen::VectorXd& c) const {
  ConstraintSummary s;
  double worst = -1e300;
  const int m = static_cast<int>(c.size());
  for (int i = 0; i < m; ++i) {
    if (c[i] > worst) {
      worst = c[i];
      s.worst_index = i;
    }
    const double v = std::max(0.0, c[i]);
    if (v <= 0.0) continue;
    ++s.violated_count;
    s.sum_squared_violation += v * v;
    s.max_violation_pct = std::max(s.max_violation_pct, v);
    const bool obstacle = is_obstacle_row(i);
    if (obstacle)
      s.max_obstacle_violation_pct = std::max(s.max_obstacle_violation_pct, v);
    else
      s.max_performance_violation_pct = std::max(s.max_performance_violation_pct, v);
  }
  return s;
}

bool PlanningProblem::is_obstacle_row(int row) const {
  if (row < final_row()) return row % kConstraintsPerPoint == kObstacle;
  return row == final_row() || row >= final_row() + 1 + path_rate_rows();
}

std::string PlanningProblem::row_name(int row) const {
  const int n = params_.collocation_points;
  if (row <= final_row() || row >= num_constraints()) return constraint_row_name(row, n);
  const int extra = row - final_row() - 1;
  if (extra < path_rate_rows())
    return std::string(extra % 2 == 0 ? "flight path rate max" : "flight path rate min") + " at point " +
           std::to_string(extra / 2 + 1);
  const int sub = extra - path_rate_rows();
  const int substeps = params_.obstacle_substeps;
  return "obstacle between points " + std::to_string(sub / substeps) + " and " + std::to_string(sub / substeps + 1) +
         " (t = " + std::to_string(sub_t_[static_cast<std::size_t>(sub)]) + " s)";
}

std::string constraint_row_name(int row, int collocation_points) {
  static const char* const kNames[kConstraintsPerPoint] = {
      "throttle max",      "throttle min",      "bank max",        "bank min",        "load factor max",
      "load factor min",   "down max",          "down min",        "speed max",       "speed min",
      "down rate max",     "down rate min",     "speed rate max",  "speed rate min",  "bank rate max",
      "bank rate min",     "obstacle"};
  if (row == kConstraintsPerPoint * collocation_points) return "final range rate";
  if (row < 0 || row > kConstraintsPerPoint * collocation_points) return "none";
  return std::string(kNames[row % kConstraintsPerPoint]) + " at point " + std::to_string(row / kConstraintsPerPoint);
}

ResultClass PlanningProblem::classify(const ConstraintSummary& s) const {
  // Table 5.3.
  const double ft = params_.feasible_tolerance_pct, at = params_.acceptable_tolerance_pct;
  if (s.max_violation_pct <= ft) return ResultClass::feasible;
  if (s.max_violation_pct <= at) return ResultClass::acceptable;
  const bool obst = s.max_obstacle_violation_pct > at;
  const bool perf = s.max_performance_violation_pct > at;
  if (obst && perf) return ResultClass::both_infeasible;
  if (obst) return ResultClass::infeasible_obstacle;
  return ResultClass::infeasible_performance;
}

TrajectorySample PlanningProblem::sample_point(const std::array<std::array<double, 8>, 3>& coef, double t_s) const {
  double v[3], a[3], j[3];
  TrajectorySample ts;
  ts.t_s = t_s;
  for (int k = 0; k < 3; ++k) {
    const PolyValue<double> pv = poly_evaluate(coef[k], t_s);
    ts.position_m[k] = inputs_.host.position_m[k] + pv.p;
    v[k] = pv.v;
    a[k] = pv.a;
    j[k] = pv.j;
    ts.velocity_mps[k] = pv.v;
    ts.acceleration_mps2[k] = pv.a;
    ts.jerk_mps3[k] = pv.j;
  }
  const FlatState<double> fs = inverse_dynamics(v, a, j, model_);
  ts.speed_mps = fs.speed;
  ts.track_rad = fs.track;
  ts.flight_path_rad = fs.flight_path;
  ts.throttle = fs.throttle;
  ts.load_factor = fs.load_factor;
  ts.bank_rad = fs.bank;
  ts.bank_rate_rad_s = fs.bank_rate;
  return ts;
}

// The plan's coefficients (from zbar) and its times t = 0, dt, ..., t_f,
// handed to visit(coef, t): the one loop of sample, sample_kinematics and the
// position-only measures below.
template <class Visit>
void PlanningProblem::visit_times(const VecZ& zbar, double dt_s, Visit&& visit) const {
  const VecZ z = unscale(zbar);
  std::array<std::array<double, 8>, 3> coef;
  axis_coefficients(z.data(), coef);
  const int steps = static_cast<int>(std::floor(params_.horizon_s / dt_s + 1e-9));
  for (int s = 0; s <= steps; ++s) visit(coef, std::min(params_.horizon_s, s * dt_s));
}

std::vector<TrajectorySample> PlanningProblem::sample(const VecZ& zbar, double dt_s) const {
  std::vector<TrajectorySample> out;
  visit_times(zbar, dt_s, [&](const auto& coef, double t_s) { out.push_back(sample_point(coef, t_s)); });
  return out;
}

TrajectorySample PlanningProblem::sample_at(const VecZ& zbar, double t_s) const {
  const VecZ z = unscale(zbar);
  std::array<std::array<double, 8>, 3> coef;
  axis_coefficients(z.data(), coef);
  return sample_point(coef, t_s);
}

std::vector<KinematicSample> PlanningProblem::sample_kinematics(const VecZ& zbar, double dt_s) const {
  std::vector<KinematicSample> out;
  visit_times(zbar, dt_s, [&](const auto& coef, double t_s) {
    KinematicSample& ks = out.emplace_back();
    ks.t_s = t_s;
    for (int k = 0; k < 3; ++k) {
      const PolyValue<double> pv = poly_evaluate(coef[k], t_s);
      ks.position_m[k] = inputs_.host.position_m[k] + pv.p;
      ks.velocity_mps[k] = pv.v;
      ks.acceleration_mps2[k] = pv.a;
    }
  });
  return out;
}

template <class Visit>
void PlanningProblem::visit_positions(const VecZ& zbar, double dt_s, Visit&& visit) const {
  visit_times(zbar, dt_s, [&](const auto& coef, double t_s) {
    Vec3 position;
    for (int k = 0; k < 3; ++k) position[k] = inputs_.host.position_m[k] + poly_position(coef[k], t_s);
    visit(t_s, position);
  });
}

double PlanningProblem::min_volume_ratio(const VecZ& zbar, double dt_s) const {
  double best = 1e300;
  visit_positions(zbar, dt_s, [&](double t_s, const Vec3& position_m) {
    const Vec3 d = inputs_.intruder.position_m + inputs_.intruder.velocity_mps * t_s - position_m;
    const VolumeAxes axes = protected_volume_axes(params_, t_s);
    const double a = axes.horizontal_m, b = axes.vertical_m;
    const double e = (d.x() * d.x() + d.y() * d.y()) / (a * a) + d.z() * d.z() / (b * b);
    best = std::min(best, std::sqrt(e));
  });
  return best;
}

double PlanningProblem::min_range_m(const VecZ& zbar, double dt_s) const {
  double best = 1e300;
  visit_positions(zbar, dt_s, [&](double t_s, const Vec3& position_m) {
    const Vec3 d = inputs_.intruder.position_m + inputs_.intruder.velocity_mps * t_s - position_m;
    best = std::min(best, d.norm());
  });
  return best;
}

}  // namespace cafarm::planner
