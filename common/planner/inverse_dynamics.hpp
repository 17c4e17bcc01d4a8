#pragma once
// Inverse dynamics of the planning model (thesis eq. 5.3.7-5.3.8 and their time
// derivatives): state, state rate, controls and bank rate from the flat output
// p (position) and its derivatives. Templated on the scalar type.
//
// Planning dynamics (eq. 5.2.3), NED, constants frozen at the current flight condition:
//   p-dot = V [cos g cos chi, cos g sin chi, -sin g]
//   V-dot = C1 T - C2 V^2 - C3 nz^2 / V^2 - g sin gamma
//   chi-dot = g nz sin mu / (V cos gamma),  gamma-dot = g (nz cos mu - cos gamma) / V
// Note the sign of the induced-drag term: eq. 5.2.3 prints "+ C3 nz^2/V^2" and
// eq. 5.3.8 its mirror; induced drag opposes motion (eq. 3.4.5b), so it is "-" here
// (docs/assumptions/planner.md).
// The bank rate mu-dot is the time derivative of mu = atan2(Y, X), Y = V chi-dot cos gamma,
// X = V gamma-dot + g cos gamma, obtained exactly by carrying (value, d/dt) pairs
// through the same formulas (p-dot -> p-ddot, p-ddot -> p-dddot).
#include <cmath>

namespace cafarm::planner {

struct ModelConstants {
  double c1 = 0.0;  // C1 [m/s^2] max cruise thrust / mass at (h0, V0), eq. 5.2.4c
  double c2 = 0.0;  // C2 [1/m] eq. 5.2.4d
  double c3 = 0.0;  // C3 [m^2/s^4] eq. 5.2.4e (with the physical sign, see above)
  double g = 9.80665;
};

template <class S>
struct FlatState {
  S speed, track, flight_path;                 // V [m/s], chi [rad], gamma [rad] (eq. 5.3.7)
  S speed_rate, track_rate, flight_path_rate;  // V-dot, chi-dot, gamma-dot
  S throttle, load_factor, bank, bank_rate;    // T-bar, n_z, mu [rad] (eq. 5.3.8), mu-dot [rad/s]
};

namespace detail {
// A value and its time derivative.
template <class S>
struct TimeDual {
  S v, d;
};
template <class S>
TimeDual<S> operator*(const TimeDual<S>& a, const TimeDual<S>& b) {
  return {a.v * b.v, a.d * b.v + a.v * b.d};
}
template <class S>
TimeDual<S> operator+(const TimeDual<S>& a, const TimeDual<S>& b) {
  return {a.v + b.v, a.d + b.d};
}
template <class S>
TimeDual<S> operator-(const TimeDual<S>& a, const TimeDual<S>& b) {
  return {a.v - b.v, a.d - b.d};
}
template <class S>
TimeDual<S> operator/(const TimeDual<S>& a, const TimeDual<S>& b) {
  const S q = a.v / b.v;
  return {q, (a.d - q * b.d) / b.v};
}
template <class S>
TimeDual<S> scale(const TimeDual<S>& a, double k) {
  return {a.v * k, a.d * k};
}
template <class S>
TimeDual<S> dual_sqrt(const TimeDual<S>& a) {
  using std::sqrt;
  const S r = sqrt(a.v);
  return {r, a.d / (2.0 * r)};
}
}  // namespace detail

// Track and flight-path angles chi, gamma [rad] of a velocity (eq. 5.3.7), on values.
struct TrackAndFlightPath {
  double track, flight_path;
};
inline TrackAndFlightPath track_and_flight_path(double v_north, double v_east, double v_down) {
  const double h = std::sqrt(v_north * v_north + v_east * v_east);
  return {std::atan2(v_east, v_north), -std::atan2(v_down, h)};
}

// v = p-dot, a = p-ddot, j = p-dddot, each [north, east, down]. With
// kAttitude false, track, flight_path and track_rate are left zero: the NLP's
// rows need none of them and its L3 cost only their values, which it takes
// from track_and_flight_path (the same bits), so the derivatives of two
// atan2 and a division per point are not carried. Without
// `flight_path_rate`, that is left zero too (the NLP has no flight-path-rate
// rows unless PlannerParams turns them on).
template <class S, bool kAttitude = true>
FlatState<S> inverse_dynamics(const S (&v)[3], const S (&a)[3], const S (&j)[3], const ModelConstants& k,
                              bool flight_path_rate = true) {
  using std::atan2;
  using std::sqrt;
  using D = detail::TimeDual<S>;
  const D v1{v[0], a[0]}, v2{v[1], a[1]}, v3{v[2], a[2]};
  const D a1{a[0], j[0]}, a2{a[1], j[1]}, a3{a[2], j[2]};
  const D h2 = v1 * v1 + v2 * v2;
  const D h = detail::dual_sqrt(h2);
  const D vv2 = h2 + v3 * v3;
  const D vv = detail::dual_sqrt(vv2);
  // Y = V chi-dot cos gamma, X = V gamma-dot + g cos gamma (eq. 5.3.8).
  const D cross = v1 * a2 - v2 * a1;
  const D horiz_dot = v1 * a1 + v2 * a2;
  const D y = cross / h;
  const D x = (v3 * horiz_dot - a3 * h2) / (vv * h) + detail::scale(h / vv, k.g);

  FlatState<S> s;
  s.speed = vv.v;
  if constexpr (kAttitude) {
    s.track = atan2(v[1], v[0]);
    s.flight_path = -atan2(v[2], h.v);
    s.track_rate = cross.v / h2.v;
  } else {
    s.track = s.flight_path = s.track_rate = S(0.0);
  }
  s.speed_rate = (horiz_dot.v + v[2] * a[2]) / vv.v;
  s.flight_path_rate = flight_path_rate ? S((v[2] * horiz_dot.v - a[2] * h2.v) / (vv2.v * h.v)) : S(0.0);
  const S n2 = x.v * x.v + y.v * y.v;
  s.bank = atan2(y.v, x.v);
  s.bank_rate = (y.d * x.v - y.v * x.d) / n2;
  s.load_factor = sqrt(n2) / k.g;
  const S sin_gamma = -v[2] / vv.v;
  s.throttle = (s.speed_rate + k.c2 * vv2.v + k.c3 * (s.load_factor * s.load_factor) / vv2.v + k.g * sin_gamma) / k.c1;
  return s;
}

// Forward planning dynamics eq. 5.2.3 (with the physical induced-drag sign):
// x = [p1, p2, p3, V, chi, gamma], u = [T-bar, n_z, mu]. Used by tests to integrate.
inline void planning_dynamics(const double (&x)[6], double throttle, double load_factor, double bank,
                              const ModelConstants& k, double (&xdot)[6]) {
  const double V = x[3], chi = x[4], gam = x[5];
  xdot[0] = V * std::cos(gam) * std::cos(chi);
  xdot[1] = V * std::cos(gam) * std::sin(chi);
  xdot[2] = -V * std::sin(gam);
  xdot[3] = k.c1 * throttle - k.c2 * V * V - k.c3 * load_factor * load_factor / (V * V) - k.g * std::sin(gam);
  xdot[4] = k.g * load_factor * std::sin(bank) / (V * std::cos(gam));
  xdot[5] = k.g * (load_factor * std::cos(bank) - std::cos(gam)) / V;
}

}  // namespace cafarm::planner
