#include "host/host.hpp"
#include "core/validation.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "core/exact_shortcuts.hpp"
#include "core/isa.hpp"
#include "core/random.hpp"

namespace cafarm {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kG = IsaConstants::g0;

// Cheap wrap to (-pi, pi] for angles at most one turn out of range.
inline double wrap_near(double a) {
  if (a > kPi) return a - 2.0 * kPi;
  if (a <= -kPi) return a + 2.0 * kPi;
  return a;
}

inline double clamp_to(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }

// Rate limit then range limit of one control (Algorithm 3.1, with the rate
// limits u_dot_max / u_dot_min where the printed algorithm has u_max / u_min).
inline double constrain(double ref, double est, double lo, double hi, double rate_max, double dt) {
  const double step_max = rate_max * dt;  // inf stays inf
  double cmd = ref;
  if (ref - est > step_max) {
    cmd = est + step_max;
  } else if (ref - est < -step_max) {
    cmd = est - step_max;
  }
  return clamp_to(cmd, lo, hi);
}


// Everything the right-hand side of eq. 3.4.1 needs that stays fixed over a step.
struct StepConstants {
  double rho_S_half;  // rho S / 2, with rho at the altitude of the step start
  double lift_N;      // n_z m g
  double sin_mu;
  double cos_mu;
  double throttle;
};

struct Derivative {
  double p_n, p_e, p_d, v, chi, gamma;
};

}  // namespace

const params::Registry<HostParams>& host_registry() {
  using namespace params;
  static const Registry<HostParams> r = [] {
    Registry<HostParams> g;
    auto num = [&g](const char* key, const char* member, auto access, Decl d) { g.number(key, member, access, d); };
    num("mass_kg", "mass_kg", [](auto& p) -> auto& { return p.mass_kg; },
        {.unit = unit::kg, .lo = 0, .hi = 1e6, .lo_open = true, .doc = "m: reference mass, constant", .ref = "Table B.1"});
    num("wing_area_m2", "wing_area_m2", [](auto& p) -> auto& { return p.wing_area_m2; },
        {.unit = unit::m2, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "S: wing area", .ref = "Table B.1"});
    num("thrust_ctc1_W", "thrust_ctc1_W", [](auto& p) -> auto& { return p.thrust_ctc1_W; },
        {.unit = unit::W, .lo = 0, .hi = 1e10, .lo_open = true, .doc = "C_Tc,1: BADA turboprop thrust coefficient", .ref = "eq. 3.4.3"});
    num("thrust_ctc2_m", "thrust_ctc2_m", [](auto& p) -> auto& { return p.thrust_ctc2_m; },
        {.unit = unit::m, .lo = 0, .hi = 1e6, .lo_open = true, .doc = "C_Tc,2 (> altitude_max_m: thrust stays positive)", .ref = "eq. 3.4.3"});
    num("thrust_ctc3_N", "thrust_ctc3_N", [](auto& p) -> auto& { return p.thrust_ctc3_N; },
        {.unit = unit::N, .lo = -1e8, .hi = 1e8, .doc = "C_Tc,3", .ref = "eq. 3.4.3"});
    num("thrust_ctcr", "thrust_ctcr", [](auto& p) -> auto& { return p.thrust_ctcr; },
        {.lo = 0, .hi = 1, .lo_open = true, .doc = "C_Tcr: max cruise / max climb thrust", .ref = "BADA"});
    num("drag_cd0", "drag_cd0", [](auto& p) -> auto& { return p.drag_cd0; },
        {.lo = 0, .hi = 1, .lo_open = true, .doc = "C_D0", .ref = "eq. 3.4.5"});
    num("drag_k", "drag_k", [](auto& p) -> auto& { return p.drag_k; },
        {.lo = 0, .hi = 1, .doc = "k: induced drag factor", .ref = "eq. 3.4.5"});
    num("lift_cl0", "lift_cl0", [](auto& p) -> auto& { return p.lift_cl0; },
        {.lo = -5, .hi = 5, .doc = "C_L0", .ref = "eq. 3.4.5"});
    num("lift_cl_alpha_per_rad", "lift_cl_alpha_per_rad", [](auto& p) -> auto& { return p.lift_cl_alpha_per_rad; },
        {.unit = unit::per_rad, .lo = 0, .hi = 100, .lo_open = true, .doc = "C_L_alpha", .ref = "eq. 3.4.5"});
    num("alpha_min_deg", "alpha_min_rad", [](auto& p) -> auto& { return p.alpha_min_rad; },
        {.unit = unit::deg, .lo = -90, .hi = 90, .lo_open = true, .hi_open = true, .doc = "lowest angle of attack (< alpha_max_deg)", .ref = "eq. 3.4.7"});
    num("alpha_max_deg", "alpha_max_rad", [](auto& p) -> auto& { return p.alpha_max_rad; },
        {.unit = unit::deg, .lo = -90, .hi = 90, .lo_open = true, .hi_open = true, .doc = "highest angle of attack", .ref = "eq. 3.4.7, Table B.1"});
    num("bank_max_deg", "bank_max_rad", [](auto& p) -> auto& { return p.bank_max_rad; },
        {.unit = unit::deg, .lo = 0, .hi = 80, .lo_open = true, .hi_open = true, .doc = "|mu| limit", .ref = "Table B.1"});
    num("bank_rate_max_deg_s", "bank_rate_max_rad_s", [](auto& p) -> auto& { return p.bank_rate_max_rad_s; },
        {.unit = unit::deg_s, .lo = 0, .hi = kUnbounded, .lo_open = true, .doc = "|mu-dot| limit", .ref = "Table B.1"});
    num("load_factor_max_structural", "load_factor_max_structural", [](auto& p) -> auto& { return p.load_factor_max_structural; },
        {.lo = 1, .hi = 20, .lo_open = true, .doc = "n_z,max^str", .ref = "Table B.1"});
    num("load_factor_min_structural", "load_factor_min_structural", [](auto& p) -> auto& { return p.load_factor_min_structural; },
        {.lo = -20, .hi = 1, .hi_open = true, .doc = "n_z,min^str (open)", .ref = "not in the thesis"});
    num("load_factor_rate_max_per_s", "load_factor_rate_max_per_s", [](auto& p) -> auto& { return p.load_factor_rate_max_per_s; },
        {.unit = unit::per_s, .lo = 0, .hi = kUnbounded, .lo_open = true, .doc = "load factor rate limit (inf: none)", .ref = "none in the thesis"});
    num("throttle_min", "throttle_min", [](auto& p) -> auto& { return p.throttle_min; },
        {.lo = -1, .hi = 2, .doc = "lowest throttle (< throttle_max)", .ref = "eq. 3.4.6"});
    num("throttle_max", "throttle_max", [](auto& p) -> auto& { return p.throttle_max; },
        {.lo = 0, .hi = 2, .lo_open = true, .doc = "highest throttle", .ref = "eq. 3.4.6"});
    num("throttle_rate_max_per_s", "throttle_rate_max_per_s", [](auto& p) -> auto& { return p.throttle_rate_max_per_s; },
        {.unit = unit::per_s, .lo = 0, .hi = kUnbounded, .lo_open = true, .doc = "throttle rate limit (inf: none)", .ref = "none in the thesis"});
    num("altitude_max_ft", "altitude_max_m", [](auto& p) -> auto& { return p.altitude_max_m; },
        {.unit = unit::ft, .lo = 0, .hi = 36089, .lo_open = true, .doc = "h_max (ISA troposphere at most)", .ref = "eq. 3.4.7"});
    num("airspeed_min_mps", "airspeed_min_mps", [](auto& p) -> auto& { return p.airspeed_min_mps; },
        {.unit = unit::mps, .lo = 0, .hi = 1000, .lo_open = true, .doc = "V_a,min (< airspeed_max_mps)", .ref = "eq. 3.4.7"});
    num("airspeed_max_mps", "airspeed_max_mps", [](auto& p) -> auto& { return p.airspeed_max_mps; },
        {.unit = unit::mps, .lo = 0, .hi = 1000, .lo_open = true, .doc = "V_a,max", .ref = "eq. 3.4.7"});
    num("tau_airspeed_s", "tau_airspeed_s", [](auto& p) -> auto& { return p.tau_airspeed_s; },
        {.unit = unit::s, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "desired dynamics time constant, airspeed", .ref = "eq. 3.4.23, Table 3.7"});
    num("tau_heading_s", "tau_heading_s", [](auto& p) -> auto& { return p.tau_heading_s; },
        {.unit = unit::s, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "desired dynamics time constant, heading", .ref = "eq. 3.4.23, Table 3.7"});
    num("tau_flight_path_s", "tau_flight_path_s", [](auto& p) -> auto& { return p.tau_flight_path_s; },
        {.unit = unit::s, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "desired dynamics time constant, flight path", .ref = "eq. 3.4.23, Table 3.7"});
    num("airspeed_rate_max_ft_s2", "airspeed_rate_max_mps2", [](auto& p) -> auto& { return p.airspeed_rate_max_mps2; },
        {.unit = unit::ft_s2, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "|V_a-dot| limit of the flight control system", .ref = "Table 3.7"});
    num("turn_rate_max_deg_s", "turn_rate_max_rad_s", [](auto& p) -> auto& { return p.turn_rate_max_rad_s; },
        {.unit = unit::deg_s, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "|chi-dot| limit", .ref = "Table 3.7"});
    num("flight_path_rate_max_deg_s", "flight_path_rate_max_rad_s", [](auto& p) -> auto& { return p.flight_path_rate_max_rad_s; },
        {.unit = unit::deg_s, .lo = 0, .hi = 1e4, .lo_open = true, .doc = "|gamma-dot| limit", .ref = "Table 3.7 note b"});
    num("protect_airspeed_min_kt", "protect_airspeed_min_mps", [](auto& p) -> auto& { return p.protect_airspeed_min_mps; },
        {.unit = unit::kt, .lo = 0, .hi = 2000, .lo_open = true, .doc = "envelope protection, lowest airspeed (< the highest)", .ref = "Table 3.7"});
    num("protect_airspeed_max_kt", "protect_airspeed_max_mps", [](auto& p) -> auto& { return p.protect_airspeed_max_mps; },
        {.unit = unit::kt, .lo = 0, .hi = 2000, .lo_open = true, .doc = "envelope protection, highest airspeed", .ref = "Table 3.7"});
    num("protect_vertical_speed_min_ft_min", "protect_vertical_speed_min_mps",
        [](auto& p) -> auto& { return p.protect_vertical_speed_min_mps; },
        {.unit = unit::ft_min, .lo = -1e5, .hi = 1e5, .doc = "envelope protection, lowest vertical speed (< the highest)", .ref = "Table 3.7"});
    num("protect_vertical_speed_max_ft_min", "protect_vertical_speed_max_mps",
        [](auto& p) -> auto& { return p.protect_vertical_speed_max_mps; },
        {.unit = unit::ft_min, .lo = -1e5, .hi = 1e5, .doc = "envelope protection, highest vertical speed", .ref = "Table 3.7"});
    g.boolean("reference_feedforward", "reference_feedforward", [](auto& p) -> auto& { return p.reference_feedforward; },
              "add a feasible reference ramp's rate to the desired dynamics", "not in the thesis");
    num("dt_s", "dt_s", [](auto& p) -> auto& { return p.dt_s; },
        {.unit = unit::s, .lo = 0, .hi = 1, .lo_open = true, .doc = "default step for callers", .ref = "-"});
    g.boolean("navigation_noise", "navigation_noise", [](auto& p) -> auto& { return p.navigation_noise; },
              "navigation error epsilon on (the thesis's experiments: off)", "eq. 3.4.12");
    num("nav_sigma_position_m", "nav_sigma_position_m", [](auto& p) -> auto& { return p.nav_sigma_position_m; },
        {.unit = unit::m, .lo = 0, .hi = 1e5, .doc = "navigation position error, 1 sigma per axis", .ref = "eq. 3.4.12"});
    num("nav_sigma_velocity_mps", "nav_sigma_velocity_mps", [](auto& p) -> auto& { return p.nav_sigma_velocity_mps; },
        {.unit = unit::mps, .lo = 0, .hi = 1e3, .doc = "navigation velocity error, 1 sigma per axis", .ref = "eq. 3.4.12"});
    num("nav_sigma_attitude_deg", "nav_sigma_attitude_rad", [](auto& p) -> auto& { return p.nav_sigma_attitude_rad; },
        {.unit = unit::deg, .lo = 0, .hi = 180, .doc = "navigation attitude error, 1 sigma per angle", .ref = "eq. 3.4.12"});
    return g;
  }();
  return r;
}

std::vector<std::string> HostParams::validate() const {
  std::vector<std::string> e = host_registry().validate(*this, "host.");
  auto relation = [&e](bool ok, const char* message) {
    if (!ok) e.push_back(std::string("host.") + message);
  };
  relation(thrust_ctc2_m > altitude_max_m, "thrust_ctc2_m: allowed > altitude_max_ft (thrust stays positive)");
  relation(alpha_min_rad < alpha_max_rad, "alpha_min_deg: allowed < alpha_max_deg");
  relation(throttle_min < throttle_max, "throttle_min: allowed < throttle_max");
  relation(airspeed_min_mps < airspeed_max_mps, "airspeed_min_mps: allowed < airspeed_max_mps");
  relation(protect_airspeed_min_mps < protect_airspeed_max_mps, "protect_airspeed_min_kt: allowed < protect_airspeed_max_kt");
  relation(protect_vertical_speed_min_mps < protect_vertical_speed_max_mps,
           "protect_vertical_speed_min_ft_min: allowed < protect_vertical_speed_max_ft_min");
  relation(wind_mps.allFinite(), "wind_mps: allowed finite");
  return e;
}

HostAircraft::HostAircraft(HostParams params)
    : params_(std::move(params)), no_wind_(params_.wind_mps.isZero(0.0)) {
  require_valid(params_.validate(), "host parameters");
}

double HostAircraft::max_climb_thrust(double airspeed_mps, double altitude_m) const {
  const auto& p = params_;
  return p.thrust_ctc1_W / airspeed_mps * (1.0 - altitude_m / p.thrust_ctc2_m) + p.thrust_ctc3_N;
}

double HostAircraft::max_thrust(double airspeed_mps, double altitude_m) const {
  return params_.thrust_ctcr * max_climb_thrust(airspeed_mps, altitude_m);
}

double HostAircraft::max_load_factor(double altitude_m, double airspeed_mps) const {
  const auto& p = params_;
  const double q_s = 0.5 * isa_density(altitude_m) * airspeed_mps * airspeed_mps * p.wing_area_m2;
  const double cl = p.lift_cl0 + p.lift_cl_alpha_per_rad * p.alpha_max_rad;
  return std::min(p.load_factor_max_structural, q_s * cl / (p.mass_kg * kG));
}

double HostAircraft::min_load_factor(double altitude_m, double airspeed_mps) const {
  const auto& p = params_;
  const double q_s = 0.5 * isa_density(altitude_m) * airspeed_mps * airspeed_mps * p.wing_area_m2;
  const double cl = p.lift_cl0 + p.lift_cl_alpha_per_rad * p.alpha_min_rad;
  return std::max(p.load_factor_min_structural, q_s * cl / (p.mass_kg * kG));
}

double HostAircraft::angle_of_attack(double load_factor, double altitude_m, double airspeed_mps) const {
  const auto& p = params_;
  const double q_s = 0.5 * isa_density(altitude_m) * airspeed_mps * airspeed_mps * p.wing_area_m2;
  const double cl = load_factor * p.mass_kg * kG / q_s;
  return (cl - p.lift_cl0) / p.lift_cl_alpha_per_rad;
}

HostReference HostAircraft::reference(const HostState& state, const ManoeuvreCommand& command) const {
  const auto& p = params_;
  // Envelope protection on the vertical speed command (Table 3.7).
  const double vv = clamp_to(command.vertical_speed_mps, p.protect_vertical_speed_min_mps,
                             p.protect_vertical_speed_max_mps);
  HostReference r;
  const double va_lo = p.reference_airspeed_min_mps();
  const double va_hi = p.reference_airspeed_max_mps();
  double v_up = vv;  // air-relative vertical speed, up positive
  if (no_wind_) {
    // V_a = sqrt(Vg^2 + Vv^2), chi_a = chi (eq. 3.4.24 with no wind).
    const double vg = command.ground_speed_mps;
    r.airspeed_mps = clamp_to(std::sqrt(vg * vg + v_up * v_up), va_lo, va_hi);
    r.heading_rad = command.track_rad;
    if (r.heading_rad > kPi || r.heading_rad <= -kPi) r.heading_rad = wrap_pi(r.heading_rad);
  } else {
    // Air-relative commanded velocity = commanded ground velocity - wind.
    const double v_n = command.ground_speed_mps * std::cos(command.track_rad) - p.wind_mps.x();
    const double v_e = command.ground_speed_mps * std::sin(command.track_rad) - p.wind_mps.y();
    v_up += p.wind_mps.z();
    const double v_h2 = v_n * v_n + v_e * v_e;
    r.airspeed_mps = clamp_to(std::sqrt(v_h2 + v_up * v_up), va_lo, va_hi);
    r.heading_rad = v_h2 > 1e-6 ? std::atan2(v_e, v_n) : state.heading_rad;
  }
  // eq. 3.4.24 with the current airspeed, so that V_a sin(gamma_a) = Vv.
  const double va = std::max(state.airspeed_mps, 1.0);
  r.flight_path_rad = std::asin(clamp_to(v_up / va, -1.0, 1.0));
  // Altitude envelope 0 <= h <= h_max (eq. 3.4.7): no climbing above, no descending below.
  const double h = -state.position_m.z();
  if (h >= p.altitude_max_m) r.flight_path_rad = std::min(r.flight_path_rad, 0.0);
  if (h <= 0.0) r.flight_path_rad = std::max(r.flight_path_rad, 0.0);
  return r;
}

HostState HostAircraft::trim(const Vec3& position_m, const ManoeuvreCommand& command) const {
  const auto& p = params_;
  HostState s;
  s.position_m = position_m;
  s.airspeed_mps = p.protect_airspeed_min_mps;  // placeholder for the first reference() call
  HostReference r = reference(s, command);
  s.airspeed_mps = r.airspeed_mps;
  r = reference(s, command);  // gamma_ref with the trimmed airspeed
  s.heading_rad = wrap_pi(r.heading_rad);
  s.flight_path_rad = r.flight_path_rad;
  s.bank_rad = 0.0;
  const double h = -position_m.z();
  s.load_factor = clamp_to(std::cos(s.flight_path_rad), min_load_factor(h, s.airspeed_mps),
                           max_load_factor(h, s.airspeed_mps));
  const double q_s = 0.5 * isa_density(h) * s.airspeed_mps * s.airspeed_mps * p.wing_area_m2;
  const double lift = s.load_factor * p.mass_kg * kG;
  const double drag = q_s * p.drag_cd0 + p.drag_k * lift * lift / q_s;
  s.throttle = clamp_to((p.mass_kg * kG * std::sin(s.flight_path_rad) + drag) / max_thrust(s.airspeed_mps, h),
                        p.throttle_min, p.throttle_max);
  s.virtual_control = Vec3::Zero();
  s.last_reference = r;
  s.has_last_reference = true;
  return s;
}

namespace {

// exact::sincos with a one-entry per-thread memo (bitwise key), one memo per
// angle kind: navigation() and the following step() evaluate the same state's
// flight-path angle and heading, and on straight legs the heading repeats.
template <int Kind>
inline exact::SinCos memo_sincos(double a) {
  thread_local bool valid = false;
  thread_local std::uint64_t key = 0;
  thread_local exact::SinCos value{0.0, 1.0};
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(a);
  if (!valid || bits != key) {
    value = exact::sincos(a);
    key = bits;
    valid = true;
  }
  return value;
}
constexpr int kFlightPath = 0, kHeading = 1;

// sin and cos of (a0 + d) from those of a0: within one step the angles move by
// |d| < 0.05 rad, where the Taylor series to d^7 is exact to double precision;
// larger offsets fall back to the library functions.
struct SinCos {
  double s, c;
};
inline SinCos offset_sincos(const SinCos& base, double d) {
  double sd, cd;
  if (std::abs(d) < 0.05) {
    const double d2 = d * d;
    sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
    cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
  } else {
    sd = std::sin(d);
    cd = std::cos(d);
  }
  return SinCos{base.s * cd + base.c * sd, base.c * cd - base.s * sd};
}

// Right-hand side of eq. 3.4.1 with the force models of eq. 3.4.2-3.4.5;
// chi and gamma come as their sines and cosines.
inline Derivative rhs(const HostParams& p, const StepConstants& c, double p_d, double v, const SinCos& chi,
                      const SinCos& gamma) {
  v = std::max(v, 1.0);
  const double h = -p_d;
  const double thrust = c.throttle * p.thrust_ctcr *
                        (p.thrust_ctc1_W / v * (1.0 - h / p.thrust_ctc2_m) + p.thrust_ctc3_N);
  const double q_s = c.rho_S_half * v * v;
  // D = q S (C_D0 + k C_L^2) with C_L = L / (q S).
  const double drag = q_s * p.drag_cd0 + p.drag_k * c.lift_N * c.lift_N / q_s;
  const double inv_m = 1.0 / p.mass_kg;
  Derivative d;
  d.p_n = v * gamma.c * chi.c + p.wind_mps.x();
  d.p_e = v * gamma.c * chi.s + p.wind_mps.y();
  d.p_d = -v * gamma.s + p.wind_mps.z();
  d.v = (thrust - drag) * inv_m - kG * gamma.s;
  d.chi = c.lift_N * inv_m * c.sin_mu / (v * gamma.c);
  d.gamma = (c.lift_N * inv_m * c.cos_mu - kG * gamma.c) / v;
  return d;
}

}  // namespace

void HostAircraft::step(HostState& s, const ManoeuvreCommand& command, double dt) const {
  const auto& p = params_;
  const double h = -s.position_m.z();
  const double v = std::max(s.airspeed_mps, 1.0);
  const double rho = isa_density(h);  // once per step; h changes by metres within it
  const double rho_s_half = 0.5 * rho * p.wing_area_m2;
  const double q_s = rho_s_half * v * v;
  const double mg = p.mass_kg * kG;

  // Desired dynamics (eq. 3.4.22-3.4.23) limited by the flight control system.
  const HostReference r = reference(s, command);
  double ff_v = 0.0, ff_chi = 0.0, ff_gamma = 0.0;  // optional reference feed-forward
  if (p.reference_feedforward && s.has_last_reference) {
    auto feasible = [](double rate, double limit) { return std::abs(rate) <= limit ? rate : 0.0; };
    ff_v = feasible((r.airspeed_mps - s.last_reference.airspeed_mps) / dt, p.airspeed_rate_max_mps2);
    ff_chi = feasible(wrap_near(r.heading_rad - s.last_reference.heading_rad) / dt, p.turn_rate_max_rad_s);
    ff_gamma = feasible((r.flight_path_rad - s.last_reference.flight_path_rad) / dt, p.flight_path_rate_max_rad_s);
  }
  s.last_reference = r;
  s.has_last_reference = true;
  const double vdot = clamp_to((r.airspeed_mps - s.airspeed_mps) / p.tau_airspeed_s + ff_v,
                               -p.airspeed_rate_max_mps2, p.airspeed_rate_max_mps2);
  const double chidot = clamp_to(wrap_near(r.heading_rad - s.heading_rad) / p.tau_heading_s + ff_chi,
                                 -p.turn_rate_max_rad_s, p.turn_rate_max_rad_s);
  const double gammadot = clamp_to((r.flight_path_rad - s.flight_path_rad) / p.tau_flight_path_s + ff_gamma,
                                   -p.flight_path_rate_max_rad_s, p.flight_path_rate_max_rad_s);
  s.virtual_control = Vec3(vdot, chidot, gammadot);

  // Dynamic inversion (eq. 3.4.17, 3.4.19) and constraint handling
  // (Algorithm 3.1) in dependency order: mu first, then n_z with the limited
  // mu (eq. 3.4.17c), then the throttle with the drag of the limited n_z.
  const exact::SinCos gamma_sc = memo_sincos<kFlightPath>(s.flight_path_rad);
  const double cg = gamma_sc.c;
  const double sg = gamma_sc.s;
  const double vertical = v * gammadot + kG * cg;
  const double mu_ref = exact::atan2(v * chidot * cg, vertical);
  const double mu = constrain(mu_ref, s.bank_rad, -p.bank_max_rad, p.bank_max_rad, p.bank_rate_max_rad_s, dt);
  const exact::SinCos mu_sc = exact::sincos(mu);
  const double cos_mu = mu_sc.c;
  const double sin_mu = mu_sc.s;
  const double nz_ref = vertical / (kG * cos_mu);
  const double cl_s = q_s / mg;  // n_z per unit C_L
  const double nz_hi = std::min(p.load_factor_max_structural,
                                cl_s * (p.lift_cl0 + p.lift_cl_alpha_per_rad * p.alpha_max_rad));
  const double nz_lo = std::min(nz_hi, std::max(p.load_factor_min_structural,
                                                cl_s * (p.lift_cl0 + p.lift_cl_alpha_per_rad * p.alpha_min_rad)));
  const double nz = constrain(nz_ref, s.load_factor, nz_lo, nz_hi, p.load_factor_rate_max_per_s, dt);
  const double lift = nz * mg;
  const double drag = q_s * p.drag_cd0 + p.drag_k * lift * lift / q_s;
  const double t_max = p.thrust_ctcr * (p.thrust_ctc1_W / v * (1.0 - h / p.thrust_ctc2_m) + p.thrust_ctc3_N);
  const double thr_ref = (p.mass_kg * vdot + mg * sg + drag) / t_max;
  const double thr = constrain(thr_ref, s.throttle, p.throttle_min, p.throttle_max, p.throttle_rate_max_per_s, dt);
  s.bank_rad = mu;
  s.load_factor = nz;
  s.throttle = thr;

  // RK4 with the controls held over the step.
  const StepConstants c{rho_s_half, lift, sin_mu, cos_mu, thr};
  const double pd0 = s.position_m.z(), v0 = s.airspeed_mps, x0 = s.heading_rad;
  const exact::SinCos chi0_sc = memo_sincos<kHeading>(x0);
  const SinCos chi0{chi0_sc.s, chi0_sc.c};
  const SinCos gam0{sg, cg};
  const Derivative k1 = rhs(p, c, pd0, v0, chi0, gam0);
  const double hdt = 0.5 * dt;
  const Derivative k2 = rhs(p, c, pd0 + hdt * k1.p_d, v0 + hdt * k1.v, offset_sincos(chi0, hdt * k1.chi),
                            offset_sincos(gam0, hdt * k1.gamma));
  const Derivative k3 = rhs(p, c, pd0 + hdt * k2.p_d, v0 + hdt * k2.v, offset_sincos(chi0, hdt * k2.chi),
                            offset_sincos(gam0, hdt * k2.gamma));
  const Derivative k4 = rhs(p, c, pd0 + dt * k3.p_d, v0 + dt * k3.v, offset_sincos(chi0, dt * k3.chi),
                            offset_sincos(gam0, dt * k3.gamma));
  const double w = dt / 6.0;
  s.position_m.x() += w * (k1.p_n + 2.0 * (k2.p_n + k3.p_n) + k4.p_n);
  s.position_m.y() += w * (k1.p_e + 2.0 * (k2.p_e + k3.p_e) + k4.p_e);
  s.position_m.z() += w * (k1.p_d + 2.0 * (k2.p_d + k3.p_d) + k4.p_d);
  s.airspeed_mps += w * (k1.v + 2.0 * (k2.v + k3.v) + k4.v);
  s.heading_rad = wrap_near(s.heading_rad + w * (k1.chi + 2.0 * (k2.chi + k3.chi) + k4.chi));
  s.flight_path_rad += w * (k1.gamma + 2.0 * (k2.gamma + k3.gamma) + k4.gamma);
  s.time_s += dt;
}

HostFeedback HostAircraft::feedback(const HostState& s) const {
  const auto& p = params_;
  const double h = -s.position_m.z();
  const StepConstants c{0.5 * isa_density(h) * p.wing_area_m2, s.load_factor * p.mass_kg * kG, std::sin(s.bank_rad),
                        std::cos(s.bank_rad), s.throttle};
  const Derivative d = rhs(p, c, s.position_m.z(), s.airspeed_mps, SinCos{std::sin(s.heading_rad), std::cos(s.heading_rad)},
                           SinCos{std::sin(s.flight_path_rad), std::cos(s.flight_path_rad)});
  return HostFeedback{h, s.airspeed_mps, s.heading_rad, s.flight_path_rad, d.v, d.chi, d.gamma};
}

HostNavigation HostAircraft::navigation(const HostState& s) const {
  const auto& p = params_;
  const exact::SinCos gamma = memo_sincos<kFlightPath>(s.flight_path_rad);
  const exact::SinCos chi = memo_sincos<kHeading>(s.heading_rad);
  const double cg = gamma.c;
  HostNavigation n;
  n.position_m = s.position_m;
  n.velocity_mps = Vec3(s.airspeed_mps * cg * chi.c, s.airspeed_mps * cg * chi.s, -s.airspeed_mps * gamma.s) +
                   p.wind_mps;
  const double h = -s.position_m.z();
  n.roll_rad = s.bank_rad;                                                                  // phi = mu
  n.pitch_rad = angle_of_attack(s.load_factor, h, std::max(s.airspeed_mps, 1.0)) + s.flight_path_rad;  // theta
  n.yaw_rad = s.heading_rad;                                                                // psi = chi_a
  n.airspeed_mps = s.airspeed_mps;
  n.flight_path_rad = s.flight_path_rad;
  return n;
}

HostNavigation HostAircraft::navigation(const HostState& s, RandomStream* noise) const {
  HostNavigation n = navigation(s);
  if (!params_.navigation_noise || noise == nullptr) return n;
  const auto& p = params_;
  for (int i = 0; i < 3; ++i) n.position_m[i] += p.nav_sigma_position_m * noise->normal();
  for (int i = 0; i < 3; ++i) n.velocity_mps[i] += p.nav_sigma_velocity_mps * noise->normal();
  n.roll_rad += p.nav_sigma_attitude_rad * noise->normal();
  n.pitch_rad += p.nav_sigma_attitude_rad * noise->normal();
  n.yaw_rad = wrap_pi(n.yaw_rad + p.nav_sigma_attitude_rad * noise->normal());
  return n;
}

}  // namespace cafarm
