#pragma once
// Seventh-degree position polynomial of one axis (thesis eq. 5.3.9-5.3.11).
//   p(t) = a0 + a1 t + a2 t^2/2 + a3 t^3/6 + a4 t^4/12 + a5 t^5/20 + a6 t^6/30 + a7 t^7/42
// The coefficients meet the eight boundary values
//   b = [p0, p-dot0, p-ddot0, p-dddot0, pf, p-dotf, p-ddotf, p-dddotf] at t = 0 and t = t_f.
// Eq. 5.3.11 as printed uses the same powers of t_f in every row; the solution of
// eq. 5.3.10 (derived symbolically, checked in tests) has t_f^-(k-3) .. t_f^-k for a_k.
// Templated on the scalar type (double, or an AutoDiff scalar for gradients).
#include <array>

namespace cafarm::planner {

template <class S>
std::array<S, 8> poly_coefficients(const std::array<S, 8>& b, double tf) {
  const S& p0 = b[0];
  const S& v0 = b[1];
  const S& a0 = b[2];
  const S& j0 = b[3];
  const S& pf = b[4];
  const S& vf = b[5];
  const S& af = b[6];
  const S& jf = b[7];
  const double t1 = 1.0 / tf, t2 = t1 * t1, t3 = t2 * t1, t4 = t3 * t1;
  const S dp = pf - p0;
  std::array<S, 8> a;
  a[0] = p0;
  a[1] = v0;
  a[2] = a0;
  a[3] = j0;
  a[4] = -(8.0 * j0 + 2.0 * jf) * t1 + (30.0 * af - 60.0 * a0) * t2 - (240.0 * v0 + 180.0 * vf) * t3 +
         420.0 * dp * t4;
  a[5] = ((20.0 * j0 + 10.0 * jf) * t1 + (200.0 * a0 - 140.0 * af) * t2 + (900.0 * v0 + 780.0 * vf) * t3 -
          1680.0 * dp * t4) *
         t1;
  a[6] = (-(20.0 * j0 + 15.0 * jf) * t1 + (195.0 * af - 225.0 * a0) * t2 - (1080.0 * v0 + 1020.0 * vf) * t3 +
          2100.0 * dp * t4) *
         t2;
  a[7] = ((7.0 * j0 + 7.0 * jf) * t1 + (84.0 * a0 - 84.0 * af) * t2 + (420.0 * v0 + 420.0 * vf) * t3 -
          840.0 * dp * t4) *
         t3;
  return a;
}

// Position and its first three derivatives at time t (eq. 5.3.9a-d).
template <class S>
struct PolyValue {
  S p, v, a, j;
};

// Position only (eq. 5.3.9a).
template <class S>
S poly_position(const std::array<S, 8>& a, double t) {
  const double t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t, t6 = t5 * t, t7 = t6 * t;
  return a[0] + a[1] * t + a[2] * (t2 / 2.0) + a[3] * (t3 / 6.0) + a[4] * (t4 / 12.0) + a[5] * (t5 / 20.0) +
         a[6] * (t6 / 30.0) + a[7] * (t7 / 42.0);
}

// The same into four given places (the NLP's derivative-carrying scalars are
// assigned where they are used, not copied out of a PolyValue).
template <class S>
void poly_evaluate_into(const std::array<S, 8>& a, double t, S& p, S& v, S& acc, S& j) {
  const double t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t, t6 = t5 * t;
  p = poly_position(a, t);
  v = a[1] + a[2] * t + a[3] * (t2 / 2.0) + a[4] * (t3 / 3.0) + a[5] * (t4 / 4.0) + a[6] * (t5 / 5.0) +
      a[7] * (t6 / 6.0);
  acc = a[2] + a[3] * t + a[4] * t2 + a[5] * t3 + a[6] * t4 + a[7] * t5;
  j = a[3] + 2.0 * a[4] * t + 3.0 * a[5] * t2 + 4.0 * a[6] * t3 + 5.0 * a[7] * t4;
}

template <class S>
PolyValue<S> poly_evaluate(const std::array<S, 8>& a, double t) {
  PolyValue<S> r;
  poly_evaluate_into(a, t, r.p, r.v, r.a, r.j);
  return r;
}

}  // namespace cafarm::planner
