#pragma once
// The trajectory planning problem (thesis Problem 5.2.1) transcribed into the
// 15-variable NLP of Problem 5.3.1 (§5.3), with the reduced solution space,
// initial guess and scaling of §5.4.1-5.4.2.
//
// Inputs (all @frame N, NED, SI):
//   host      position p_H [m], inertial velocity [m/s], acceleration [m/s^2]
//             (eq. 5.3.14b: the initial acceleration of the plan), airspeed V0 [m/s]
//             (flight condition for the frozen constants, eq. 5.2.4); no wind, so the
//             planning speed V is both ground speed and airspeed.
//   intruder  estimated position [m] and velocity [m/s] (projected linearly, eq. 5.2.10)
//   route     p_rou(t) = point + velocity * t, t from the planning instant (L1, eq. 5.2.21;
//             chi_rou, gamma_rou of eq. 5.2.18 from its velocity)
// The resolution frame has its origin at the host position at the planning instant
// (eq. 5.2.14), axes NED.
//
// Variables. The solver works on the scaled reduced vector z-bar in [-1, 1]^15
// (eq. 5.4.11); z is its physical form
//   z = [Vf, r_pf, Phi_pf, p3f, jf1, jf2, jf3, j01, j02, j03, af1, af2, af3, gamma_f, chi_f]
// which is eq. 5.3.19 with the final horizontal position in cylindrical form
// (eq. 5.4.4: p1f = r cos(Phi + chi0), p2f = r sin(Phi + chi0)).
// xi is eq. 5.3.19 itself: [Vf, p1f, p2f, p3f, jf(3), j0(3), af(3), gamma_f, chi_f].
//
// Constraints c (17 N + 1, eq. 5.3.23), normalised by eq. 5.4.12-5.4.13 and in percent
// (Remark 5.4): c_i <= 0 is satisfied, c_i = 1 means a 1 % violation of its limit.
// Row order: the 17 rows of each point, the final range rate (row 17 N), then the
// improved logic's extra rows when PlannerParams turns them on (none in the
// thesis's NLP): the flight-path rate max / min of points 1..N-1, and the
// obstacle row at obstacle_substeps instants inside each of the N-1 intervals.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/frames.hpp"
#include "planner/inverse_dynamics.hpp"
#include "planner/params.hpp"
#include "planner/polynomial.hpp"

namespace cafarm::planner {

using VecZ = Eigen::Matrix<double, kNumVariables, 1>;

struct HostPlanState {
  Vec3 position_m = Vec3::Zero();        // @frame N
  Vec3 velocity_mps = Vec3::Zero();      // @frame N, inertial
  Vec3 acceleration_mps2 = Vec3::Zero(); // @frame N, inertial (eq. 5.3.14b)
  double airspeed_mps = 0.0;             // V0, true airspeed (eq. 5.2.4c)
};

struct IntruderEstimate {
  Vec3 position_m = Vec3::Zero();    // @frame N
  Vec3 velocity_mps = Vec3::Zero();  // @frame N
};

struct Route {
  Vec3 point_m = Vec3::Zero();       // route position at the planning instant @frame N
  Vec3 velocity_mps = Vec3::Zero();  // route velocity @frame N (constant)
};

struct PlanningInputs {
  HostPlanState host;
  IntruderEstimate intruder;
  Route route;
};

// A steady host: acceleration from a coordinated level turn at bank mu
// (chi-dot = g tan mu / V_horizontal), zero speed rate.
HostPlanState steady_host_state(const Vec3& position_m, const Vec3& velocity_mps, double bank_rad);

// Route continuing the host's current velocity from its current position.
Route straight_route(const HostPlanState& host);

// Maximum / minimum normal load factor at the flight condition (Remark 5.1, js31.md):
// n = q S C_L / (m g0), C_L = C_L0 + C_L_alpha alpha_lim, capped by n_max^str.
double load_factor_max(const PlannerParams& p, double altitude_m, double airspeed_mps);
double load_factor_min(const PlannerParams& p, double altitude_m, double airspeed_mps);

struct ConstraintSummary {
  double max_violation_pct = 0.0;              // ||c+||_inf
  double max_obstacle_violation_pct = 0.0;     // c_o+ : obstacle rows and final range rate
  double max_performance_violation_pct = 0.0;  // ||c_p+||_inf : the other 16 rows per point
  double sum_squared_violation = 0.0;          // ||c+||_2^2
  int violated_count = 0;                      // elements > 0
  int worst_index = -1;                        // index of the largest element
};

// Readable name of constraint row k of the 17 N + 1 vector (e.g. "obstacle at
// point 3", "final range rate"), and the time of its collocation point.
// (Extra rows: PlanningProblem::row_name.)
std::string constraint_row_name(int row, int collocation_points);

// Result classes of Table 5.3 (tolerances in PlannerParams).
enum class ResultClass { feasible, acceptable, infeasible_obstacle, infeasible_performance, both_infeasible };
std::string to_string(ResultClass c);

// One sample of a planned trajectory.
struct TrajectorySample {
  double t_s = 0.0;
  Vec3 position_m = Vec3::Zero();       // absolute @frame N
  Vec3 velocity_mps = Vec3::Zero();     // @frame N
  Vec3 acceleration_mps2 = Vec3::Zero();
  Vec3 jerk_mps3 = Vec3::Zero();
  double speed_mps = 0.0, track_rad = 0.0, flight_path_rad = 0.0;
  double throttle = 0.0, load_factor = 0.0, bank_rad = 0.0, bank_rate_rad_s = 0.0;
};

// A plan's kinematics alone (what sample() gives, without the inverse dynamics):
// what the trajectory tracker follows.
struct KinematicSample {
  double t_s = 0.0;
  Vec3 position_m = Vec3::Zero();  // absolute @frame N
  Vec3 velocity_mps = Vec3::Zero();
  Vec3 acceleration_mps2 = Vec3::Zero();
};

inline double value_of(double x) { return x; }
template <class S>
double value_of(const S& x) {
  return x.value();
}

class PlanningProblem {
 public:
  PlanningProblem(const PlanningInputs& inputs, const PlannerParams& params);

  const PlannerParams& params() const { return params_; }
  const PlanningInputs& inputs() const { return inputs_; }
  const ModelConstants& model() const { return model_; }
  int num_points() const { return params_.collocation_points; }
  int num_constraints() const { return final_row() + 1 + path_rate_rows() + substep_rows(); }
  // Row of the final range-rate constraint (eq. 5.2.17).
  int final_row() const { return kConstraintsPerPoint * params_.collocation_points; }
  // Obstacle rows: per point, the final range rate and the substep rows.
  bool is_obstacle_row(int row) const;
  // Readable name of any row, extra rows included.
  std::string row_name(int row) const;
  double load_factor_max() const { return nz_max_; }
  double load_factor_min() const { return nz_min_; }
  const VecZ& lower() const { return lo_; }  // bounds on z (physical)
  const VecZ& upper() const { return hi_; }
  double initial_track() const { return chi0_; }
  // Time of collocation point i [s] from the planning instant (eq. 5.3.22).
  double collocation_time_s(int i) const { return t_[static_cast<std::size_t>(i)]; }

  // Scaling eq. 5.4.11 and its inverse.
  VecZ scale(const VecZ& z) const;
  VecZ unscale(const VecZ& zbar) const;
  // eq. 5.3.19 <-> z.
  Eigen::VectorXd xi_from_z(const VecZ& z) const;
  VecZ z_from_xi(const Eigen::VectorXd& xi) const;
  // z-bar of an eq. 5.3.19 vector, clamped into [-1, 1].
  VecZ zbar_from_xi(const Eigen::VectorXd& xi) const;

  // Initial guess eq. 5.4.10 (scaled).
  VecZ initial_guess() const;

  // The one evaluation of constraints and cost, for any scalar type. zbar: 15
  // scaled variables; c: 17 N + 1 outputs; cost_terms: 8 raw terms F_i or nullptr
  // (constraints only); returns the scaled cost F-bar (eq. 5.4.14) or 0 without costs.
  template <class S>
  S evaluate(const S* zbar, S* c, S* cost_terms) const;

  // double conveniences
  Eigen::VectorXd constraints(const VecZ& zbar) const;
  double cost(const VecZ& zbar) const;
  std::array<double, kNumCostTerms> cost_terms(const VecZ& zbar) const;
  ConstraintSummary summarize(const Eigen::VectorXd& c) const;
  ResultClass classify(const ConstraintSummary& s) const;

  // Dense samples of the plan at t = 0, dt, ..., t_f.
  std::vector<TrajectorySample> sample(const VecZ& zbar, double dt_s) const;
  // The sample of the plan at time t alone (what sample() gives at t): the warm
  // start and the advance need one instant, not the whole horizon.
  TrajectorySample sample_at(const VecZ& zbar, double t_s) const;
  // sample()'s times, positions, velocities and accelerations, the same bits.
  std::vector<KinematicSample> sample_kinematics(const VecZ& zbar, double dt_s) const;
  // Min over t in [0, t_f] (step dt) of sqrt(E(t)) of eq. 5.2.8 with the growing
  // axes: > 1 means outside the protected volume all the time.
  double min_volume_ratio(const VecZ& zbar, double dt_s) const;
  double min_range_m(const VecZ& zbar, double dt_s) const;

 private:
  template <class S>
  void axis_coefficients(const S* z, std::array<std::array<S, 8>, 3>& coef) const;
  TrajectorySample sample_point(const std::array<std::array<double, 8>, 3>& coef, double t_s) const;
  template <class Visit>
  void visit_times(const VecZ& zbar, double dt_s, Visit&& visit) const;
  // The plan's absolute positions at t = 0, dt, ..., t_f (sample()'s, without
  // the inverse dynamics), handed to visit(t, position).
  template <class Visit>
  void visit_positions(const VecZ& zbar, double dt_s, Visit&& visit) const;
  int path_rate_rows() const {
    return params_.flight_path_rate_max_rad_s > 0.0 ? 2 * (params_.collocation_points - 1) : 0;
  }
  int substep_rows() const { return params_.obstacle_substeps * (params_.collocation_points - 1); }

  PlanningInputs inputs_;
  PlannerParams params_;
  ModelConstants model_;
  double nz_max_ = 2.5, nz_min_ = 0.0;
  double chi0_ = 0.0, gamma0_ = 0.0, v0_ = 0.0;
  double chi_route_ = 0.0, gamma_route_ = 0.0;  // chi_rou unwrapped to near chi0
  double rho0_ = 1.0;
  Vec3 vel0_ = Vec3::Zero(), acc0_ = Vec3::Zero();
  Vec3 intr_p0_ = Vec3::Zero(), intr_v_ = Vec3::Zero();    // relative to the host origin
  Vec3 route_p0_ = Vec3::Zero(), route_v_ = Vec3::Zero();  // relative to the host origin
  // limits in the resolution frame
  double down_min_ = 0.0, down_max_ = 0.0;
  VecZ lo_, hi_;
  std::vector<double> t_;           // collocation times (eq. 5.3.22)
  std::vector<double> inv_a2_, inv_b2_;  // 1/a(t)^2, 1/b(t)^2 at the collocation points
  std::vector<double> sub_t_, sub_inv_a2_, sub_inv_b2_;  // the same at the substep instants
};

// ---------------------------------------------------------------------------
// Template implementation.

namespace detail {
// eq. 5.4.12 (maximum) and 5.4.13 (minimum), in percent (Remark 5.4).
template <class S>
S rel_max(const S& x, double xmax) {
  if (xmax != 0.0) return S((x - xmax) * (100.0 / std::fabs(xmax)));
  return S(x * 100.0);
}
template <class S>
S rel_min(const S& x, double xmin) {
  if (xmin != 0.0) return S((xmin - x) * (100.0 / std::fabs(xmin)));
  return S(x * -100.0);
}
template <class S>
S smooth_abs(const S& x, double eps) {
  using std::sqrt;
  return S(sqrt(x * x + eps * eps) - eps);
}
}  // namespace detail

template <class S>
void PlanningProblem::axis_coefficients(const S* z, std::array<std::array<S, 8>, 3>& coef) const {
  using std::cos;
  using std::sin;
  const S& vf = z[0];
  const S& r = z[1];
  const S& phi = z[2];
  const S az = phi + chi0_;
  const S& gam = z[13];
  const S& chi = z[14];
  const S cg = cos(gam);
  const S pf[3] = {r * cos(az), r * sin(az), z[3]};
  const S velf[3] = {vf * cg * cos(chi), vf * cg * sin(chi), -vf * sin(gam)};
  for (int j = 0; j < 3; ++j) {
    const std::array<S, 8> b = {S(0.0),   S(vel0_[j]), S(acc0_[j]), z[7 + j],
                                pf[j],    velf[j],     z[10 + j],   z[4 + j]};
    coef[j] = poly_coefficients(b, params_.horizon_s);
  }
}

template <class S>
S PlanningProblem::evaluate(const S* zbar, S* c, S* cost_terms) const {
  using std::sqrt;
  S z[kNumVariables];
  for (int i = 0; i < kNumVariables; ++i) z[i] = lo_[i] + (zbar[i] + 1.0) * (0.5 * (hi_[i] - lo_[i]));
  std::array<std::array<S, 8>, 3> coef;
  axis_coefficients(z, coef);

  const PlannerParams& P = params_;
  const int n = P.collocation_points;
  const double vs = P.vertical_speed_max_mps;
  S route_sum = S(0.0), conv_sum = S(0.0);
  double invis_sum = 0.0;
  S rr_final = S(0.0);
  for (int i = 0; i < n; ++i) {
    const double t = t_[i];
    S p[3], v[3], a[3], j[3];
    for (int k = 0; k < 3; ++k) poly_evaluate_into(coef[k], t, p[k], v[k], a[k], j[k]);
    const FlatState<S> fs = inverse_dynamics<S, false>(v, a, j, model_, P.flight_path_rate_max_rad_s > 0.0);
    S* ci = c + kConstraintsPerPoint * i;
    ci[kThrottleMax] = detail::rel_max(fs.throttle, P.throttle_max);
    ci[kThrottleMin] = detail::rel_min(fs.throttle, P.throttle_min);
    ci[kBankMax] = detail::rel_max(fs.bank, P.bank_max_rad);
    ci[kBankMin] = detail::rel_min(fs.bank, -P.bank_max_rad);
    ci[kLoadMax] = detail::rel_max(fs.load_factor, nz_max_);
    ci[kLoadMin] = detail::rel_min(fs.load_factor, nz_min_);
    ci[kDownMax] = detail::rel_max(p[2], down_max_);
    ci[kDownMin] = detail::rel_min(p[2], down_min_);
    ci[kSpeedMax] = detail::rel_max(fs.speed, P.speed_max_mps);
    ci[kSpeedMin] = detail::rel_min(fs.speed, P.speed_min_mps);
    ci[kDownRateMax] = detail::rel_max(v[2], vs);
    ci[kDownRateMin] = detail::rel_min(v[2], -vs);
    ci[kSpeedRateMax] = detail::rel_max(fs.speed_rate, P.speed_rate_max_mps2);
    ci[kSpeedRateMin] = detail::rel_min(fs.speed_rate, -P.speed_rate_max_mps2);
    ci[kBankRateMax] = detail::rel_max(fs.bank_rate, P.bank_rate_max_rad_s);
    ci[kBankRateMin] = detail::rel_min(fs.bank_rate, -P.bank_rate_max_rad_s);
    if (i > 0 && P.flight_path_rate_max_rad_s > 0.0) {
      // Not at point 0: eq. 5.3.14 fixes its acceleration, so no variable changes it.
      S* cr = c + final_row() + 1 + 2 * (i - 1);
      cr[0] = detail::rel_max(fs.flight_path_rate, P.flight_path_rate_max_rad_s);
      cr[1] = detail::rel_min(fs.flight_path_rate, -P.flight_path_rate_max_rad_s);
    }
    // Obstacle (eq. 5.2.8, 5.2.10-5.2.11): outside iff E > 1; minimum constraint on E.
    S d[3];
    for (int k = 0; k < 3; ++k) d[k] = (intr_p0_[k] + intr_v_[k] * t) - p[k];
    const S e = (d[0] * d[0] + d[1] * d[1]) * inv_a2_[i] + d[2] * d[2] * inv_b2_[i];
    ci[kObstacle] = detail::rel_min(e, 1.0);

    const bool need_rr = cost_terms != nullptr || i == n - 1;
    if (need_rr) {
      S vr[3];
      for (int k = 0; k < 3; ++k) vr[k] = intr_v_[k] - v[k];
      const S dot = d[0] * vr[0] + d[1] * vr[1] + d[2] * vr[2];
      const S range = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const S rdot = dot / range;  // eq. 5.2.15
      if (i == n - 1) rr_final = rdot;
      if (cost_terms != nullptr) {
        const double w = (i == 0 || i == n - 1) ? 0.5 : 1.0;  // trapezoid (eq. 5.3.24)
        S dev2 = S(0.0);
        for (int k = 0; k < 3; ++k) {
          const S dr = p[k] - (route_p0_[k] + route_v_[k] * t);
          dev2 = dev2 + dr * dr;
        }
        route_sum = route_sum + w * dev2;                 // L1 (eq. 5.2.21)
        if (value_of(dot) < 0.0) {
          conv_sum = conv_sum - w * rdot;                 // L2 (eq. 5.2.23)
          // L3 (eq. 5.2.25-5.2.30): converging and the intruder outside the FOR.
          // Piecewise constant: evaluated on values only.
          const TrackAndFlightPath attitude = track_and_flight_path(value_of(v[0]), value_of(v[1]), value_of(v[2]));
          const double mu = value_of(fs.bank), chi = attitude.track, gam = attitude.flight_path;
          const double V = value_of(fs.speed), nz = value_of(fs.load_factor);
          const double alpha = (2.0 * nz * P.mass_kg * model_.g / (rho0_ * V * V * P.wing_area_m2) - P.cl0) /
                               P.cl_alpha_per_rad;  // eq. 5.2.26
          const double th = alpha + gam;
          const double cf = std::cos(mu), sf = std::sin(mu), ct = std::cos(th), st = std::sin(th);
          const double cp = std::cos(chi), sp = std::sin(chi);
          const double dn = value_of(d[0]), de = value_of(d[1]), dd = value_of(d[2]);
          const double xb = ct * cp * dn + ct * sp * de - st * dd;
          const double yb = (sf * st * cp - cf * sp) * dn + (sf * st * sp + cf * cp) * de + sf * ct * dd;
          const double zb = (cf * st * cp + sf * sp) * dn + (cf * st * sp - sf * cp) * de + cf * ct * dd;
          const double rb = std::sqrt(xb * xb + yb * yb + zb * zb);
          const double az = std::atan2(yb, xb);
          const double el = std::atan2(-zb, std::sqrt(xb * xb + yb * yb));
          const bool in_for = rb <= P.for_range_m && std::fabs(az) <= P.for_azimuth_rad &&
                              std::fabs(el) <= P.for_elevation_rad;
          if (!in_for) invis_sum += w;
        }
      }
    }
  }
  // Final range-rate constraint (eq. 5.2.17): psi_f = -r-dot <= 0; limit 0 -> eq. 5.4.12 "x".
  c[kConstraintsPerPoint * n] = detail::rel_max(S(-rr_final), 0.0);
  // The obstacle row between collocation points (extra rows, off in the thesis's NLP).
  S* cs = c + final_row() + 1 + path_rate_rows();
  for (std::size_t k = 0; k < sub_t_.size(); ++k) {
    const double t = sub_t_[k];
    S d[3];
    for (int j = 0; j < 3; ++j) d[j] = (intr_p0_[j] + intr_v_[j] * t) - poly_position(coef[j], t);
    const S e = (d[0] * d[0] + d[1] * d[1]) * sub_inv_a2_[k] + d[2] * d[2] * sub_inv_b2_[k];
    cs[k] = detail::rel_min(e, 1.0);
  }

  if (cost_terms == nullptr) return S(0.0);
  const double h = P.horizon_s / (n - 1);
  cost_terms[kCostRoute] = h * route_sum;
  cost_terms[kCostConverging] = h * conv_sum;
  cost_terms[kCostInvisibility] = S(h * invis_sum);
  cost_terms[kCostTrack] = z[14] - chi_route_;
  cost_terms[kCostFlightPath] = z[13] - gamma_route_;
  cost_terms[kCostAccelNorth] = z[10];
  cost_terms[kCostAccelEast] = z[11];
  cost_terms[kCostAccelDown] = z[12];
  S total = S(0.0);
  for (int k = 0; k < kNumCostTerms; ++k) {
    const S mag = k < kCostTrack ? cost_terms[k] : detail::smooth_abs(cost_terms[k], P.smooth_abs_eps);
    total = total + mag * (P.cost_weights[k] / P.cost_scales[k]);  // eq. 5.4.14-5.4.15 (F_des = 0)
  }
  return total;
}

}  // namespace cafarm::planner
