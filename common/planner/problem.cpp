#include "planner/problem.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/isa.hpp"

namespace cafarm::planner {

namespace {

template <class T>
void check_range(std::vector<std::string>& errors, const char* field, T value, T lo, T hi) {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream os;
    os << field << " = " << value << " is outside the allowed range [" << lo << ", " << hi << "]";
    errors.push_back(os.str());
  }
}

}  // namespace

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

std::vector<std::string> PlannerParams::validate() const {
  std::vector<std::string> e;
  check_range(e, "horizon_s", horizon_s, 1.0, 300.0);
  check_range(e, "collocation_points", collocation_points, 3, 1000);
  check_range(e, "mass_kg", mass_kg, 1.0, 1e6);
  check_range(e, "wing_area_m2", wing_area_m2, 0.1, 1e4);
  check_range(e, "cd0", cd0, 0.0, 1.0);
  check_range(e, "k_induced", k_induced, 0.0, 1.0);
  check_range(e, "ctc1_W", ctc1_W, 1.0, 1e9);
  check_range(e, "ctc2_m", ctc2_m, 1000.0, 1e6);
  check_range(e, "ctcr", ctcr, 0.01, 2.0);
  check_range(e, "cl_alpha_per_rad", cl_alpha_per_rad, 0.1, 20.0);
  check_range(e, "alpha_max_rad", alpha_max_rad, 0.0, 0.6);
  check_range(e, "alpha_min_rad", alpha_min_rad, -0.6, alpha_max_rad);
  check_range(e, "load_factor_structural", load_factor_structural, 1.0, 10.0);
  check_range(e, "throttle_max", throttle_max, throttle_min, 2.0);
  check_range(e, "bank_max_rad", bank_max_rad, 0.01, 1.5);
  check_range(e, "bank_rate_max_rad_s", bank_rate_max_rad_s, 0.001, 2.0);
  check_range(e, "speed_min_mps", speed_min_mps, 1.0, speed_max_mps);
  check_range(e, "speed_max_mps", speed_max_mps, speed_min_mps, 400.0);
  check_range(e, "vertical_speed_max_mps", vertical_speed_max_mps, 0.01, 100.0);
  check_range(e, "speed_rate_max_mps2", speed_rate_max_mps2, 0.001, 20.0);
  check_range(e, "altitude_max_m", altitude_max_m, altitude_min_m + 1.0, 20000.0);
  check_range(e, "separation_horizontal_m", separation_horizontal_m, 0.1, 1e5);
  check_range(e, "separation_vertical_m", separation_vertical_m, 0.1, 1e5);
  check_range(e, "volume_scale", volume_scale, 0.01, 100.0);
  check_range(e, "growth_factor", growth_factor, 1.0, 100.0);
  check_range(e, "growth_time_constant_s", growth_time_constant_s, 0.1, 1e4);
  check_range(e, "volume_margin_horizontal_m", volume_margin_horizontal_m, 0.0, 1e5);
  check_range(e, "volume_margin_vertical_m", volume_margin_vertical_m, 0.0, 1e5);
  check_range(e, "volume_margin_rate_mps", volume_margin_rate_mps, 0.0, 1e3);
  check_range(e, "volume_growth_offset_s", volume_growth_offset_s, 0.0, 1e4);
  check_range(e, "volume_margin_vertical_accel_mps2", volume_margin_vertical_accel_mps2, 0.0, 100.0);
  check_range(e, "volume_margin_accel_time_max_s", volume_margin_accel_time_max_s, 0.0, 1e4);
  check_range(e, "flight_path_rate_max_rad_s", flight_path_rate_max_rad_s, 0.0, 1.0);
  check_range(e, "obstacle_substeps", obstacle_substeps, 0, 20);
  check_range(e, "final_azimuth_max_rad", final_azimuth_max_rad, 0.01, 3.14159);
  check_range(e, "jerk_max_mps3", jerk_max_mps3, 1e-3, 1e4);
  check_range(e, "track_change_max_rad", track_change_max_rad, 0.01, 3.14159);
  check_range(e, "final_accel_long_max_mps2", final_accel_long_max_mps2, 1e-3, 100.0);
  check_range(e, "final_accel_norm_max_mps2", final_accel_norm_max_mps2, 1e-3, 100.0);
  for (int k = 0; k < kNumCostTerms; ++k) {
    const std::string w = "cost_weights[" + std::to_string(k) + "]";
    const std::string s = "cost_scales[" + std::to_string(k) + "]";
    check_range(e, w.c_str(), cost_weights[k], 0.0, 1.0);  // w_i in [0, 1] (eq. 5.4.14)
    check_range(e, s.c_str(), cost_scales[k], 1e-9, 1e12);
  }
  check_range(e, "smooth_abs_eps", smooth_abs_eps, 1e-12, 1.0);
  check_range(e, "penalty_rho", penalty_rho, 0.0, 1e12);
  check_range(e, "penalty_kappa", penalty_kappa, 0.0, 1e6);
  check_range(e, "feasible_tolerance_pct", feasible_tolerance_pct, 0.0, acceptable_tolerance_pct);
  check_range(e, "acceptable_tolerance_pct", acceptable_tolerance_pct, feasible_tolerance_pct, 1e6);
  return e;
}

std::vector<std::string> HookeJeevesParams::validate() const {
  std::vector<std::string> e;
  check_range(e, "step_base", step_base, 1.0001, 100.0);
  check_range(e, "step_count", step_count, 1, 1000);
  for (int k = 0; k < kNumVariables; ++k) {
    const std::string d = "directions[" + std::to_string(k) + "]";
    check_range(e, d.c_str(), directions[k], 1e-12, 10.0);
  }
  check_range(e, "objective_tolerance", objective_tolerance, 0.0, 1e6);
  check_range(e, "stage1_max_evaluations", stage1_max_evaluations, 1, 100000000);
  check_range(e, "stage2_max_evaluations", stage2_max_evaluations, 0, 100000000);
  return e;
}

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

std::vector<TrajectorySample> PlanningProblem::sample(const VecZ& zbar, double dt_s) const {
  const VecZ z = unscale(zbar);
  std::array<std::array<double, 8>, 3> coef;
  axis_coefficients(z.data(), coef);
  std::vector<TrajectorySample> out;
  const int steps = static_cast<int>(std::floor(params_.horizon_s / dt_s + 1e-9));
  for (int s = 0; s <= steps; ++s) {
    const double t = std::min(params_.horizon_s, s * dt_s);
    double v[3], a[3], j[3];
    TrajectorySample ts;
    ts.t_s = t;
    for (int k = 0; k < 3; ++k) {
      const PolyValue<double> pv = poly_evaluate(coef[k], t);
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
    out.push_back(ts);
  }
  return out;
}

double PlanningProblem::min_volume_ratio(const VecZ& zbar, double dt_s) const {
  double best = 1e300;
  for (const TrajectorySample& s : sample(zbar, dt_s)) {
    const Vec3 d = inputs_.intruder.position_m + inputs_.intruder.velocity_mps * s.t_s - s.position_m;
    const VolumeAxes axes = protected_volume_axes(params_, s.t_s);
    const double a = axes.horizontal_m, b = axes.vertical_m;
    const double e = (d.x() * d.x() + d.y() * d.y()) / (a * a) + d.z() * d.z() / (b * b);
    best = std::min(best, std::sqrt(e));
  }
  return best;
}

double PlanningProblem::min_range_m(const VecZ& zbar, double dt_s) const {
  double best = 1e300;
  for (const TrajectorySample& s : sample(zbar, dt_s)) {
    const Vec3 d = inputs_.intruder.position_m + inputs_.intruder.velocity_mps * s.t_s - s.position_m;
    best = std::min(best, d.norm());
  }
  return best;
}

}  // namespace cafarm::planner
