// Goldfarb-Idnani dual active-set method (D. Goldfarb, A. Idnani, "A numerically stable dual method for solving
// strictly convex quadratic programs", Math. Programming 27, 1983) in range-space form: with H = L L' and the active
// normals N, L^-1 N = V R (V orthonormal columns, R upper triangular) so that their J1 = L^-T V and
// J2 J2' = H^-1 - J1 J1'. Adds append a Gram-Schmidt column (re-orthogonalised once when needed), drops use Givens
// rotations on R and V. Warm start from a guessed active set.
//
// Why this algorithm (measured on this 2-core machine while it was shared, load average 5-10; docs/qp-solver.md):
//  - H and A change every control step, so every method refactorises every step. A dual active-set method needs one
//    Cholesky of H (n = 48: ~4 us here) and then O(n^2 + nq) per active-set change, no KKT refactorisation and no
//    phase 1: the unconstrained minimum is always dual feasible, so the warm start is simply "make the previous
//    (shifted) active set active, drop negative multipliers", usually followed by 0-1 iterations in the MPC.
//  - Measured, MPC family n = 48, m = 96, warm-started (bench_solver BM_MpcWarm/4): the textbook form with an
//    explicit J = L^-T updated by Givens rotations gave 56 us median wall time; the range-space form used here
//    (L^-1 N = V R, J2 never formed) gives ~20 us median wall / ~13 us CPU best-of-5, and Ipopt (interior point,
//    MUMPS, same QPs) ~40 ms median, i.e. ~2000x slower. Not implemented, estimated: a dense interior point needs
//    10-30 factorisations per solve (each ~ our whole solve), ADMM hundreds of O(n^2 + mn) iterations for 1e-8.
//  - Infeasibility is detected exactly (a violated constraint that no dual step can reach), redundant / dependent
//    constraints are skipped by the rank test, and every add / drop counts against max_iterations.
#include "solver/qp.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "solver/qp_recorder.hpp"

namespace ev4wd::qp {

namespace {

// Rotates columns (a, b) of m in place: a' = c a + s b, b' = -s a + c b. No temporaries, no allocation.
void rotate_columns(Eigen::MatrixXd& m, Eigen::Index a, Eigen::Index b, double c, double s) {
  double* pa = m.col(a).data();
  double* pb = m.col(b).data();
  const Eigen::Index rows = m.rows();
  for (Eigen::Index i = 0; i < rows; ++i) {
    const double va = pa[i];
    const double vb = pb[i];
    pa[i] = c * va + s * vb;
    pb[i] = -s * va + c * vb;
  }
}

// x * 0 is NaN exactly when x is inf or NaN. Eight independent sums (contiguous storage) so the compiler vectorises
// without a long dependency chain: ~0.5 us for H and A at n = 48, m = 100.
bool all_finite(const double* v, Eigen::Index size) {
  std::array<double, 8> acc{};
  Eigen::Index i = 0;
  for (; i + 8 <= size; i += 8) {
    for (std::size_t j = 0; j < 8; ++j) acc[j] += v[i + static_cast<Eigen::Index>(j)] * 0.0;
  }
  double total = 0.0;
  for (; i < size; ++i) total += v[i] * 0.0;
  for (double a : acc) total += a;
  return total == 0.0;
}

}  // namespace

Error Solver::setup(Eigen::Index n, Eigen::Index m, const Settings& settings) {
  set_up_ = false;
  if (const Error e = validate(settings); e != Error::kOk) return e;
  if (n < 1 || m < 0) return Error::kInvalidDimension;
  settings_ = settings;
  n_ = n;
  m_ = m;
  const auto nu = static_cast<std::size_t>(n);
  const auto mu = static_cast<std::size_t>(m);
  l_.setZero(n, n);
  h_factored_.setZero(n, n);
  factor_valid_ = false;
  v_.setZero(n, n);
  r_.setZero(n, n);
  wn_.setZero(n, n);
  wn_ids_.assign(nu, -1);
  active_.assign(nu + 1, -1);
  active_is_eq_.assign(nu + 1, 0);
  is_active_.assign(2 * (nu + mu), 0);
  mult_.setZero(n + 1);
  x_.setZero(n);
  w_.setZero(n);
  d_.setZero(n);
  z_.setZero(n);
  rr_.setZero(n + 1);
  tmp_n_.setZero(n);
  tmp_q_.setZero(n);
  ax_.setZero(m);
  inv_row_norm_.setOnes(m);
  warm_ids_.assign(nu + mu, -1);
  warm_bounds_copy_.assign(nu, ActiveState::kInactive);
  warm_rows_copy_.assign(mu, ActiveState::kInactive);
  warm_x_copy_.setZero(n);
  solution_.x.setZero(n);
  solution_.y.setZero(m);
  solution_.z.setZero(n);
  solution_.bound_state.assign(nu, ActiveState::kInactive);
  solution_.row_state.assign(mu, ActiveState::kInactive);
  info_ = Info{};
  set_up_ = true;
  return Error::kOk;
}

WarmStart Solver::warm_start_from_last() const {
  return WarmStart{&solution_.x, solution_.bound_state, solution_.row_state};
}

bool Solver::is_equality(const Problem& p, Eigen::Index k) const {
  return k < n_ ? p.lb(k) == p.ub(k) : p.l(k - n_) == p.u(k - n_);
}

double Solver::slack(const Problem& p, int id) const {
  const Eigen::Index k = id / 2;
  const double v = k < n_ ? x_(k) : p.a.row(k - n_).dot(x_);
  if (k < n_) return (id & 1) ? p.ub(k) - v : v - p.lb(k);
  return (id & 1) ? p.u(k - n_) - v : v - p.l(k - n_);
}

double Solver::rhs(const Problem& p, int id) const {
  const Eigen::Index k = id / 2;
  const bool upper = (id & 1) != 0;
  const double bound = k < n_ ? (upper ? p.ub(k) : p.lb(k)) : (upper ? p.u(k - n_) : p.l(k - n_));
  return upper ? -bound : bound;
}

// w = L^-1 np for the signed normal np of constraint id.
void Solver::load_normal(const Problem& p, int id) {
  const Eigen::Index k = id / 2;
  const double sign = (id & 1) ? -1.0 : 1.0;
  if (k < n_) {
    // L lower triangular: L^-1 e_k is zero above k.
    w_.head(k).setZero();
    w_.tail(n_ - k).setZero();
    w_(k) = sign;
    l_.bottomRightCorner(n_ - k, n_ - k).triangularView<Eigen::Lower>().solveInPlace(w_.tail(n_ - k));
  } else {
    w_ = sign * p.a.row(k - n_).transpose();
    l_.triangularView<Eigen::Lower>().solveInPlace(w_);
  }
}

// Splits w = L^-1 np into d = V' w (the part in the span of the active normals) and w <- w - V d (classical
// Gram-Schmidt, repeated once when it cancelled more than half of the norm). Returns ||L^-1 np||^2 (so that
// ||w||^2 / that is the relative rank test).
double Solver::orthogonalise() {
  const double norm2 = w_.squaredNorm();
  if (q_ == 0) return norm2;
  const auto v1 = v_.leftCols(q_);
  d_.head(q_).noalias() = v1.transpose() * w_;
  w_.noalias() -= v1 * d_.head(q_);
  if (w_.squaredNorm() < 0.5 * norm2) {
    tmp_q_.head(q_).noalias() = v1.transpose() * w_;
    d_.head(q_) += tmp_q_.head(q_);
    w_.noalias() -= v1 * tmp_q_.head(q_);
  }
  return norm2;
}

double Solver::project_normal(const Problem& p, int id) {
  load_normal(p, id);
  return orthogonalise();
}

Error Solver::check(const Problem& p, const WarmStart& w) const {
  if (p.h.rows() != n_ || p.h.cols() != n_ || p.f.size() != n_ || p.lb.size() != n_ || p.ub.size() != n_ ||
      p.a.rows() != m_ || p.a.cols() != n_ || p.l.size() != m_ || p.u.size() != m_) {
    return Error::kDimensionMismatch;
  }
  if ((w.x != nullptr && w.x->size() != n_) || (!w.bounds.empty() && std::ssize(w.bounds) != n_) ||
      (!w.rows.empty() && std::ssize(w.rows) != m_)) {
    return Error::kDimensionMismatch;
  }
  if (!settings_.check_data) return Error::kOk;
  auto finite = [](const auto& m) { return all_finite(m.data(), m.size()); };
  if (!finite(p.h) || !finite(p.f) || !finite(p.a)) return Error::kNonFiniteData;
  if (w.x != nullptr && !finite(*w.x)) return Error::kNonFiniteData;
  // !(lo <= hi) also catches NaN; infinities are allowed except on the wrong side.
  auto bounds_error = [](double lo, double hi) {
    if (std::isnan(lo) || std::isnan(hi)) return Error::kNonFiniteData;
    return Error::kInvalidBounds;
  };
  for (Eigen::Index i = 0; i < m_; ++i) {
    if (!(p.l(i) <= p.u(i)) || p.l(i) == kInf || p.u(i) == -kInf) return bounds_error(p.l(i), p.u(i));
  }
  for (Eigen::Index i = 0; i < n_; ++i) {
    if (!(p.lb(i) <= p.ub(i)) || p.lb(i) == kInf || p.ub(i) == -kInf) return bounds_error(p.lb(i), p.ub(i));
  }
  // Four independent running maxima: the transposed reads are strided, so hide the latency of the max chain.
  std::array<double, 4> asym{};
  for (Eigen::Index c = 0; c < n_; ++c) {
    Eigen::Index r = c + 1;
    for (; r + 3 < n_; r += 4) {
      for (std::size_t j = 0; j < 4; ++j) {
        const Eigen::Index rj = r + static_cast<Eigen::Index>(j);
        asym[j] = std::max(asym[j], std::abs(p.h(rj, c) - p.h(c, rj)));
      }
    }
    for (; r < n_; ++r) asym[0] = std::max(asym[0], std::abs(p.h(r, c) - p.h(c, r)));
  }
  const double asymmetry = std::max(std::max(asym[0], asym[1]), std::max(asym[2], asym[3]));
  if (asymmetry > settings_.tol_symmetry * p.h.cwiseAbs().maxCoeff()) return Error::kNotSymmetric;
  return Error::kOk;
}

// Left-looking Cholesky H = L L' into the lower triangle of l_ (only the lower triangles of H and l_ are read). With
// Settings::reuse_factorisation, an H whose lower triangle is bitwise the last factorised one keeps its factor.
bool Solver::factorise(const Problem& p) {
  if (settings_.reuse_factorisation && factor_valid_) {
    bool same = true;
    for (Eigen::Index c = 0; c < n_ && same; ++c) {
      const auto bytes = static_cast<std::size_t>(n_ - c) * sizeof(double);
      same = std::memcmp(&h_factored_(c, c), &p.h(c, c), bytes) == 0;
    }
    if (same) {
      factor_reused_ = true;
      return true;
    }
  }
  factor_reused_ = false;
  factor_valid_ = false;
  l_.triangularView<Eigen::Lower>() = p.h;
  const double max_diag = p.h.diagonal().maxCoeff();
  if (!(max_diag > 0.0)) return false;
  const double min_pivot = settings_.tol_pd * max_diag;
  for (Eigen::Index c = 0; c < n_; ++c) {
    const Eigen::Index below = n_ - c;
    if (c > 0) l_.col(c).tail(below).noalias() -= l_.block(c, 0, below, c) * l_.row(c).head(c).transpose();
    const double pivot = l_(c, c);
    if (!(pivot > min_pivot)) return false;
    const double lcc = std::sqrt(pivot);
    l_(c, c) = lcc;
    l_.col(c).tail(below - 1) /= lcc;
  }
  if (settings_.reuse_factorisation) {
    h_factored_.triangularView<Eigen::Lower>() = p.h;
    factor_valid_ = true;
  }
  return true;
}

bool Solver::out_of_time() const {
  return settings_.max_time_us > 0.0 && std::chrono::steady_clock::now() >= deadline_;
}

// 1 / ||a_i||, computed on first use in a solve (most rows are never violated) and cached; 1 for a zero row.
double Solver::inv_row_norm(const Problem& p, Eigen::Index i) {
  double& cached = inv_row_norm_(i);
  if (cached < 0.0) {
    const double norm = p.a.row(i).norm();
    cached = norm > 0.0 ? 1.0 / norm : 1.0;
  }
  return cached;
}

// Appends constraint id, whose projection is in d_ (q entries) and w_ (norm rho): R gets the column [d; rho], V the
// column w / rho.
void Solver::add_to_factorisation(int id, bool equality, double rho) {
  r_.col(q_).head(q_) = d_.head(q_);
  r_(q_, q_) = rho;
  v_.col(q_) = w_ / rho;
  active_[static_cast<std::size_t>(q_)] = id;
  active_is_eq_[static_cast<std::size_t>(q_)] = equality ? 1 : 0;
  is_active_[static_cast<std::size_t>(id)] = 1;
  if (equality) is_active_[static_cast<std::size_t>(id ^ 1)] = 1;
  ++q_;
}

// Removes active constraint number pos: delete its column of R, restore the triangle by Givens rotations on rows
// (pos, pos+1), ... and apply the same rotations to the columns of V; the last column of V then leaves the basis.
void Solver::drop_from_factorisation(Eigen::Index pos) {
  const auto upos = static_cast<std::size_t>(pos);
  const int id = active_[upos];
  is_active_[static_cast<std::size_t>(id)] = 0;
  if (active_is_eq_[upos]) is_active_[static_cast<std::size_t>(id ^ 1)] = 0;
  for (Eigen::Index k = pos; k + 1 < q_; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    r_.col(k).head(k + 2) = r_.col(k + 1).head(k + 2);
    active_[uk] = active_[uk + 1];
    active_is_eq_[uk] = active_is_eq_[uk + 1];
    mult_(k) = mult_(k + 1);
  }
  --q_;
  for (Eigen::Index k = pos; k < q_; ++k) {
    const double a = r_(k, k);
    const double b = r_(k + 1, k);
    if (b == 0.0) continue;
    const double h = std::sqrt(a * a + b * b);
    const double c = a / h;
    const double s = b / h;
    r_(k, k) = h;
    r_(k + 1, k) = 0.0;
    for (Eigen::Index t = k + 1; t < q_; ++t) {
      const double rk = r_(k, t);
      const double rk1 = r_(k + 1, t);
      r_(k, t) = c * rk + s * rk1;
      r_(k + 1, t) = -s * rk + c * rk1;
    }
    rotate_columns(v_, k, k + 1, c, s);
  }
}

// Minimiser of the QP with the active constraints as equalities and its multipliers, from the factorisation:
// g = L^-1 f, y1 = R^-T b_W, x = L^-T (V (V'g + y1) - g), u = R^-1 (y1 + V'g).
void Solver::equality_solution(const Problem& p) {
  tmp_n_ = p.f;
  l_.triangularView<Eigen::Lower>().solveInPlace(tmp_n_);
  w_ = -tmp_n_;
  if (q_ > 0) {
    for (Eigen::Index i = 0; i < q_; ++i) rr_(i) = rhs(p, active_[static_cast<std::size_t>(i)]);
    const auto rq = r_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
    rq.transpose().solveInPlace(rr_.head(q_));
    const auto v1 = v_.leftCols(q_);
    tmp_q_.head(q_).noalias() = v1.transpose() * tmp_n_;
    mult_.head(q_) = rr_.head(q_) + tmp_q_.head(q_);
    w_.noalias() += v1 * mult_.head(q_);
    rq.solveInPlace(mult_.head(q_));
  }
  l_.triangularView<Eigen::Lower>().transpose().solveInPlace(w_);
  x_ = w_;
}

void Solver::collect_warm_start(const Problem& p, const WarmStart& w) {
  warm_count_ = 0;
  const bool has_active = !w.bounds.empty() || !w.rows.empty();
  warm_has_x_ = w.x != nullptr;
  if (warm_has_x_) warm_x_copy_ = *w.x;
  std::fill(warm_bounds_copy_.begin(), warm_bounds_copy_.end(), ActiveState::kInactive);
  std::fill(warm_rows_copy_.begin(), warm_rows_copy_.end(), ActiveState::kInactive);
  std::copy(w.bounds.begin(), w.bounds.end(), warm_bounds_copy_.begin());
  std::copy(w.rows.begin(), w.rows.end(), warm_rows_copy_.begin());
  auto push = [&](Eigen::Index k, ActiveState state, double lower, double upper) {
    if (state == ActiveState::kLower && std::isfinite(lower)) {
      warm_ids_[static_cast<std::size_t>(warm_count_++)] = static_cast<int>(2 * k);
    } else if (state == ActiveState::kUpper && std::isfinite(upper)) {
      warm_ids_[static_cast<std::size_t>(warm_count_++)] = static_cast<int>(2 * k + 1);
    }
  };
  if (has_active) {
    for (Eigen::Index k = 0; k < n_; ++k) push(k, warm_bounds_copy_[static_cast<std::size_t>(k)], p.lb(k), p.ub(k));
    for (Eigen::Index i = 0; i < m_; ++i) {
      push(n_ + i, warm_rows_copy_[static_cast<std::size_t>(i)], p.l(i), p.u(i));
    }
    return;  // the active set wins; x is kept only for the recorder
  }
  if (!warm_has_x_) return;
  const double tol = settings_.warm_start_active_tol;
  auto guess = [&](Eigen::Index k, double v, double lower, double upper, double inv_norm) {
    if (std::abs(v - lower) * inv_norm <= tol) {
      push(k, ActiveState::kLower, lower, upper);
    } else if (std::abs(upper - v) * inv_norm <= tol) {
      push(k, ActiveState::kUpper, lower, upper);
    }
  };
  for (Eigen::Index k = 0; k < n_; ++k) guess(k, warm_x_copy_(k), p.lb(k), p.ub(k), 1.0);
  ax_.noalias() = p.a * warm_x_copy_;
  for (Eigen::Index i = 0; i < m_; ++i) {
    if (std::isfinite(p.l(i)) || std::isfinite(p.u(i))) guess(n_ + i, ax_(i), p.l(i), p.u(i), inv_row_norm(p, i));
  }
}

// Equalities first (never dropped), then the warm-start guess; linearly dependent ones are skipped. Then the
// equality-constrained minimiser, dropping the most negative inequality multiplier until all are >= 0: that is a
// valid starting S-pair of the dual method.
void Solver::add_warm_set(const Problem& p) {
  const double tol_rank2 = settings_.tol_rank * settings_.tol_rank;
  auto try_add = [&](int id, bool equality) {
    if (q_ >= n_) return;
    const double norm2 = project_normal(p, id);
    const double rho2 = w_.squaredNorm();
    if (rho2 > tol_rank2 * norm2) add_to_factorisation(id, equality, std::sqrt(rho2));
  };
  for (Eigen::Index k = 0; k < n_ + m_; ++k) {
    if (is_equality(p, k)) try_add(static_cast<int>(2 * k), true);
  }
  // The warm guesses' L^-1 np in blocks of up to n, by one triangular solve with many right-hand sides each (the
  // same numbers to rounding as one solve per normal, a few times faster), then added one by one as above.
  Eigen::Index cnt = 0;
  const auto add_block = [&]() {
    if (cnt == 0) return;
    l_.triangularView<Eigen::Lower>().solveInPlace(wn_.leftCols(cnt));
    for (Eigen::Index c = 0; c < cnt && q_ < n_; ++c) {
      w_ = wn_.col(c);
      const double norm2 = orthogonalise();
      const double rho2 = w_.squaredNorm();
      if (rho2 > tol_rank2 * norm2) add_to_factorisation(wn_ids_[static_cast<std::size_t>(c)], false, std::sqrt(rho2));
    }
    cnt = 0;
  };
  for (Eigen::Index i = 0; i < warm_count_; ++i) {
    const int id = warm_ids_[static_cast<std::size_t>(i)];
    if (is_active_[static_cast<std::size_t>(id)] || is_active_[static_cast<std::size_t>(id ^ 1)]) continue;
    const Eigen::Index k = id / 2;
    const double sign = (id & 1) ? -1.0 : 1.0;
    if (k < n_) {
      wn_.col(cnt).setZero();
      wn_(k, cnt) = sign;
    } else {
      wn_.col(cnt) = sign * p.a.row(k - n_).transpose();
    }
    wn_ids_[static_cast<std::size_t>(cnt)] = id;
    if (++cnt == n_) add_block();
  }
  add_block();
  for (;;) {
    equality_solution(p);
    Eigen::Index worst = -1;
    double worst_mult = 0.0;
    for (Eigen::Index i = 0; i < q_; ++i) {
      if (!active_is_eq_[static_cast<std::size_t>(i)] && mult_(i) < worst_mult) {
        worst_mult = mult_(i);
        worst = i;
      }
    }
    if (worst < 0 || iterations_ >= settings_.max_iterations || out_of_time()) return;
    ++iterations_;
    drop_from_factorisation(worst);
  }
}

// Goldfarb & Idnani's steps 1-3: pick the most violated constraint (distance to its plane), then take partial dual
// steps (dropping blocking constraints) until a full primal step makes it active.
Status Solver::dual_iterations(const Problem& p) {
  const double tol_rank2 = settings_.tol_rank * settings_.tol_rank;
  for (;;) {
    if (m_ > 0) ax_.noalias() = p.a * x_;
    double best = -settings_.tol_primal;
    int p_id = -1;
    auto consider = [&](Eigen::Index k, double v, double lower, double upper, double inv_norm) {
      const auto lo = static_cast<std::size_t>(2 * k);
      if (!is_active_[lo]) {
        const double s = (v - lower) * inv_norm;
        if (s < best) {
          best = s;
          p_id = static_cast<int>(2 * k);
        }
      }
      if (!is_active_[lo + 1]) {
        const double s = (upper - v) * inv_norm;
        if (s < best) {
          best = s;
          p_id = static_cast<int>(2 * k + 1);
        }
      }
    };
    for (Eigen::Index k = 0; k < n_; ++k) consider(k, x_(k), p.lb(k), p.ub(k), 1.0);
    for (Eigen::Index i = 0; i < m_; ++i) {
      // Only rows with a negative slack need their norm (the comparison is on the distance to the plane).
      if (ax_(i) < p.l(i) || ax_(i) > p.u(i)) consider(n_ + i, ax_(i), p.l(i), p.u(i), inv_row_norm(p, i));
    }
    if (p_id < 0) return Status::kSolved;

    double u_plus = 0.0;
    double s_p = slack(p, p_id);
    for (;;) {
      if (iterations_ >= settings_.max_iterations) return Status::kMaxIterations;
      if (out_of_time()) return Status::kTimeLimit;
      const double norm2 = project_normal(p, p_id);
      const double rho2 = w_.squaredNorm();
      const bool full_possible = q_ < n_ && rho2 > tol_rank2 * norm2;
      rr_.head(q_) = d_.head(q_);
      r_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(rr_.head(q_));
      double t1 = kInf;
      Eigen::Index block = -1;
      for (Eigen::Index i = 0; i < q_; ++i) {
        if (!active_is_eq_[static_cast<std::size_t>(i)] && rr_(i) > 0.0) {
          const double ratio = std::max(mult_(i), 0.0) / rr_(i);
          if (ratio < t1) {
            t1 = ratio;
            block = i;
          }
        }
      }
      if (!full_possible && block < 0) return Status::kInfeasible;
      ++iterations_;
      const double t2 = full_possible ? -s_p / rho2 : kInf;
      const double t = std::min(t1, t2);
      if (full_possible) {
        z_ = w_;  // primal direction H^-1 np - J1 d = L^-T w
        l_.triangularView<Eigen::Lower>().transpose().solveInPlace(z_);
        x_ += t * z_;
      }
      mult_.head(q_) -= t * rr_.head(q_);
      u_plus += t;
      if (full_possible && t2 <= t1) {
        add_to_factorisation(p_id, false, std::sqrt(rho2));
        mult_(q_ - 1) = u_plus;
        break;
      }
      drop_from_factorisation(block);
      if (full_possible) s_p = slack(p, p_id);
    }
  }
}

void Solver::finish(const Problem& p, Status status, bool ax_is_current) {
  solution_.x = x_;
  solution_.y.setZero();
  solution_.z.setZero();
  std::fill(solution_.bound_state.begin(), solution_.bound_state.end(), ActiveState::kInactive);
  std::fill(solution_.row_state.begin(), solution_.row_state.end(), ActiveState::kInactive);
  d_.setZero();  // A'y, summed over the active rows only
  for (Eigen::Index i = 0; i < q_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const int id = active_[ui];
    const Eigen::Index k = id / 2;
    const bool upper = (id & 1) != 0;
    const double dual = upper ? mult_(i) : -mult_(i);
    const ActiveState state =
        active_is_eq_[ui] ? ActiveState::kEquality : (upper ? ActiveState::kUpper : ActiveState::kLower);
    if (k < n_) {
      solution_.z(k) += dual;
      solution_.bound_state[static_cast<std::size_t>(k)] = state;
    } else {
      solution_.y(k - n_) += dual;
      solution_.row_state[static_cast<std::size_t>(k - n_)] = state;
      d_ += dual * p.a.row(k - n_).transpose();
    }
  }
  tmp_n_.noalias() = p.h * x_;
  const double objective = 0.5 * x_.dot(tmp_n_) + p.f.dot(x_);
  const double scale = 1.0 + tmp_n_.lpNorm<Eigen::Infinity>() + p.f.lpNorm<Eigen::Infinity>() +
                       d_.lpNorm<Eigen::Infinity>() + solution_.z.lpNorm<Eigen::Infinity>();
  tmp_n_ += p.f + d_ + solution_.z;
  const double dual_residual = tmp_n_.lpNorm<Eigen::Infinity>();
  double violation = 0.0;
  for (Eigen::Index k = 0; k < n_; ++k) violation = std::max({violation, p.lb(k) - x_(k), x_(k) - p.ub(k)});
  if (m_ > 0 && !ax_is_current) ax_.noalias() = p.a * x_;
  for (Eigen::Index i = 0; i < m_; ++i) violation = std::max({violation, p.l(i) - ax_(i), ax_(i) - p.u(i)});
  if (status == Status::kSolved && dual_residual > settings_.tol_dual * scale) status = Status::kInaccurate;
  info_.status = status;
  info_.iterations = iterations_;
  info_.active_constraints = static_cast<int>(q_);
  info_.objective = objective;
  info_.max_violation = violation;
  info_.dual_residual = dual_residual;
  info_.factorisation_reused = factor_reused_;
}

Error Solver::solve(const Problem& p, const WarmStart& w) {
  using Clock = std::chrono::steady_clock;
  if (!set_up_) return Error::kNotSetUp;
  const Clock::time_point t_start = Clock::now();
  if (settings_.max_time_us > 0.0) {
    deadline_ = t_start + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double, std::micro>(settings_.max_time_us));
  }
  const bool timed = settings_.time_phases;
  const auto since = [](Clock::time_point& t) {
    const Clock::time_point now = Clock::now();
    const double us = std::chrono::duration<double, std::micro>(now - t).count();
    t = now;
    return us;
  };
  Clock::time_point t = t_start;
  PhaseTimes phases;
  if (const Error e = check(p, w); e != Error::kOk) return e;
  if (timed) phases.check_us = since(t);
  if (!factorise(p)) return Error::kNotPositiveDefinite;
  if (timed) phases.factorise_us = since(t);
  inv_row_norm_.setConstant(-1.0);
  collect_warm_start(p, w);
  q_ = 0;
  iterations_ = 0;
  std::fill(is_active_.begin(), is_active_.end(), 0);
  add_warm_set(p);
  if (timed) phases.warm_set_us = since(t);
  Status status = Status::kSolved;
  if (iterations_ >= settings_.max_iterations) {
    status = Status::kMaxIterations;
  } else if (out_of_time()) {
    status = Status::kTimeLimit;
  } else {
    status = dual_iterations(p);
  }
  if (timed) phases.iterations_us = since(t);
  finish(p, status, status == Status::kSolved);
  if (timed) phases.finish_us = since(t);
  info_.phases = phases;
  if (recorder_ != nullptr) {
    WarmStart copy;
    if (warm_has_x_) copy.x = &warm_x_copy_;
    if (!w.bounds.empty() || !w.rows.empty()) {
      copy.bounds = warm_bounds_copy_;
      copy.rows = warm_rows_copy_;
    }
    recorder_->record(p, copy, solution_, info_);
  }
  return Error::kOk;
}

}  // namespace ev4wd::qp
