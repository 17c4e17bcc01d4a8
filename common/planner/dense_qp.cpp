#include "planner/dense_qp.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace cafarm::planner {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The Goldfarb-Idnani working factorisation: with N the q active row normals
// (as columns), J' N = [R; 0], R upper triangular q x q, and J' G J = I.
struct Factorisation {
  Eigen::MatrixXd J;  // n x n
  Eigen::MatrixXd R;  // n x n, upper-left q x q used
  int q = 0;

  // Givens rotation taking (x, y) to (h, 0); returns false if both are zero.
  static bool givens(double x, double y, double& c, double& s) {
    const double h = std::sqrt(x * x + y * y);  // no over/underflow at these scales; hypot is slow
    if (h == 0.0) return false;
    c = x / h;
    s = y / h;
    return true;
  }

  void rotate_columns_of_j(int i, int k, double c, double s) {
    for (int r = 0; r < J.rows(); ++r) {
      const double a = J(r, i), b = J(r, k);
      J(r, i) = c * a + s * b;
      J(r, k) = -s * a + c * b;
    }
  }

  // Adds a row whose d = J' n_p is given; returns false when it is linearly
  // dependent on the active rows.
  // d is overwritten (a workspace of the caller's: no copy per added row).
  bool add(Eigen::VectorXd& d) {
    const int n = static_cast<int>(J.rows());
    for (int j = n - 1; j > q; --j) {
      double c = 0.0, s = 0.0;
      if (!givens(d[j - 1], d[j], c, s)) continue;
      d[j - 1] = c * d[j - 1] + s * d[j];
      d[j] = 0.0;
      rotate_columns_of_j(j - 1, j, c, s);
    }
    const double scale = d.head(q + 1).cwiseAbs().maxCoeff();
    if (std::fabs(d[q]) <= 1e-13 * std::max(1.0, scale)) return false;
    R.col(q).head(q + 1) = d.head(q + 1);
    ++q;
    return true;
  }

  // Drops the active row in position k (0-based) and restores R's triangle.
  void drop(int k) {
    for (int col = k; col < q - 1; ++col) R.col(col).head(q) = R.col(col + 1).head(q);
    R.col(q - 1).setZero();
    for (int j = k; j < q - 1; ++j) {
      double c = 0.0, s = 0.0;
      if (!givens(R(j, j), R(j + 1, j), c, s)) continue;
      for (int col = j; col < q - 1; ++col) {
        const double a = R(j, col), b = R(j + 1, col);
        R(j, col) = c * a + s * b;
        R(j + 1, col) = -s * a + c * b;
      }
      R(j + 1, j) = 0.0;
      rotate_columns_of_j(j, j + 1, c, s);
    }
    --q;
  }
};

}  // namespace

QpResult solve_dense_qp(const Eigen::MatrixXd& G, const Eigen::VectorXd& a, const RowMatrix& C,
                        const Eigen::VectorXd& b, const QpOptions& options) {
  const int n = static_cast<int>(G.rows());
  const int m = static_cast<int>(C.rows());
  QpResult out;
  out.multipliers = Eigen::VectorXd::Zero(m);

  const Eigen::LLT<Eigen::MatrixXd> llt(G);
  if (llt.info() != Eigen::Success) {
    out.x = Eigen::VectorXd::Zero(n);
    return out;
  }
  Factorisation F;
  // J = L^-T: solve L' J = I (upper triangular).
  F.J = llt.matrixU().solve(Eigen::MatrixXd::Identity(n, n));
  F.R = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd x = -llt.solve(a);  // unconstrained minimum

  // Candidate rows (searched every pass) in a compact copy; the lazy rest is
  // searched only when every candidate is satisfied.
  // (Filled by index: m push_backs per QP were 1.6 % of a planning job.)
  std::vector<int> candidates(static_cast<std::size_t>(m)), lazy(static_cast<std::size_t>(m));
  std::size_t n_candidates = 0, n_lazy = 0;
  for (int i = 0; i < m; ++i) {
    if (-b[i] > options.lazy_slack)
      lazy[n_lazy++] = i;
    else
      candidates[n_candidates++] = i;
  }
  candidates.resize(n_candidates);
  lazy.resize(n_lazy);
  RowMatrix Cc(static_cast<Eigen::Index>(candidates.size()), n);
  Eigen::VectorXd bc(static_cast<Eigen::Index>(candidates.size()));
  auto rebuild_candidates = [&] {
    Cc.resize(static_cast<Eigen::Index>(candidates.size()), n);
    bc.resize(static_cast<Eigen::Index>(candidates.size()));
    for (std::size_t j = 0; j < candidates.size(); ++j) {
      Cc.row(static_cast<Eigen::Index>(j)) = C.row(candidates[j]);
      bc[static_cast<Eigen::Index>(j)] = b[candidates[j]];
    }
  };
  rebuild_candidates();

  std::vector<int> active;         // row indices, in factorisation order
  std::vector<double> u;           // their multipliers
  std::vector<char> is_active(m, 0);
  const double tol = options.feasibility_tolerance;
  const int max_iterations = options.max_iterations > 0 ? options.max_iterations : 10 * (n + m);
  // Workspaces of the loops below, allocated once per QP (same arithmetic as temporaries).
  Eigen::VectorXd slack, np(n), d(n), z(n), r(n);

  while (out.iterations < max_iterations) {
    // Step 1: the most violated row not in the active set.
    slack.noalias() = Cc * x;
    slack -= bc;
    int p = -1;
    double worst = -tol;
    for (Eigen::Index j = 0; j < slack.size(); ++j) {
      const int i = candidates[static_cast<std::size_t>(j)];
      if (!is_active[i] && slack[j] < worst) {
        worst = slack[j];
        p = i;
      }
    }
    if (p < 0 && !lazy.empty()) {  // candidates satisfied: now the lazy rows
      std::vector<int> still_lazy;
      still_lazy.reserve(lazy.size());
      const std::size_t before = candidates.size();
      for (int i : lazy) {
        const double si = C.row(i).dot(x) - b[i];
        if (si < -tol) {
          candidates.push_back(i);
          if (si < worst) {
            worst = si;
            p = i;
          }
        } else {
          still_lazy.push_back(i);
        }
      }
      lazy.swap(still_lazy);
      if (candidates.size() != before) rebuild_candidates();
    }
    if (p < 0) {
      out.solved = true;
      break;
    }
    np = C.row(p).transpose();
    double u_p = 0.0;  // the multiplier of the row being added

    // Step 2: move until row p is satisfied (full step) or an active row's
    // multiplier reaches zero (partial step: drop it, try again).
    bool added = false;
    while (out.iterations < max_iterations) {
      const int q = F.q;
      d.noalias() = F.J.transpose() * np;
      z.noalias() = F.J.rightCols(n - q) * d.tail(n - q);  // primal direction
      r.resize(q);                                         // dual direction
      if (q > 0) r = F.R.topLeftCorner(q, q).triangularView<Eigen::Upper>().solve(d.head(q));
      double t1 = kInf;
      int k = -1;
      for (int j = 0; j < q; ++j) {
        if (r[j] > 0.0 && u[j] / r[j] < t1) {
          t1 = u[j] / r[j];
          k = j;
        }
      }
      const double zn = z.dot(np);
      const double violation = np.dot(x) - b[p];
      double t2 = kInf;
      if (z.squaredNorm() > 1e-24 && zn > 0.0) t2 = -violation / zn;
      const double t = std::min(t1, t2);
      ++out.iterations;
      if (t == kInf) {
        out.infeasible = true;
        out.x = x;
        return out;
      }
      for (int j = 0; j < q; ++j) u[j] -= t * r[j];
      u_p += t;
      if (t2 == kInf) {  // dual step only
        F.drop(k);
        is_active[active[k]] = 0;
        active.erase(active.begin() + k);
        u.erase(u.begin() + k);
        continue;
      }
      x += t * z;
      if (t == t2) {  // full step: row p joins the active set
        if (!F.add(d)) {
          out.x = x;
          return out;  // numerically dependent: give up (caller falls back)
        }
        active.push_back(p);
        u.push_back(u_p);
        is_active[p] = 1;
        added = true;
        break;
      }
      F.drop(k);  // partial step
      is_active[active[k]] = 0;
      active.erase(active.begin() + k);
      u.erase(u.begin() + k);
    }
    if (!added) break;
  }
  out.x = x;
  for (std::size_t j = 0; j < active.size(); ++j) out.multipliers[active[j]] = std::max(0.0, u[j]);
  out.active = active;
  return out;
}

}  // namespace cafarm::planner
