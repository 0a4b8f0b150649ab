// Dense strictly convex QP solver for the MPC (docs/qp-solver.md): Goldfarb-Idnani dual active set with warm start.
//
//   qp::Solver solver;
//   solver.setup(n, m, settings);                        // allocates everything, once
//   each cycle: update problem values in place; solver.solve(problem, warm);   // no heap allocation
//               read solver.info(), solver.solution()
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <vector>

#include "solver/qp_types.hpp"

namespace ev4wd::qp {

class QpRecorder;

class Solver {
 public:
  /// Allocates the workspace for n variables and m general rows and validates the settings.
  Error setup(Eigen::Index n, Eigen::Index m, const Settings& settings = Settings{});

  /// Solves one QP. Returns kOk and sets info() / solution(), or an Error (then info() and solution() are
  /// unchanged). Performs no heap allocation (unless a recorder is attached).
  Error solve(const Problem& problem, const WarmStart& warm_start = WarmStart{});

  [[nodiscard]] const Info& info() const { return info_; }
  [[nodiscard]] const Solution& solution() const { return solution_; }
  [[nodiscard]] const Settings& settings() const { return settings_; }
  [[nodiscard]] Eigen::Index num_variables() const { return n_; }
  [[nodiscard]] Eigen::Index num_rows() const { return m_; }
  [[nodiscard]] bool is_set_up() const { return set_up_; }

  /// Warm start that reuses the last solution (x and active set) as is.
  [[nodiscard]] WarmStart warm_start_from_last() const;

  /// Debug option: every successful solve() is appended to the recorder (file I/O: not for the real-time loop).
  /// The recorder must outlive the solver or be detached with nullptr.
  void set_recorder(QpRecorder* recorder) { recorder_ = recorder; }

 private:
  // One side of one constraint: id = 2 * k + side, k < n a bound, k >= n the row k - n; side 0 lower, 1 upper.
  // As a GI constraint it reads  sign * (a_k' x) >= sign * bound,  sign = +1 lower / -1 upper.
  [[nodiscard]] double slack(const Problem& p, int id) const;
  [[nodiscard]] double rhs(const Problem& p, int id) const;
  double project_normal(const Problem& p, int id);
  void load_normal(const Problem& p, int id);
  double orthogonalise();
  Error check(const Problem& p, const WarmStart& w) const;
  bool factorise(const Problem& p);
  [[nodiscard]] bool out_of_time() const;
  double inv_row_norm(const Problem& p, Eigen::Index i);
  void collect_warm_start(const Problem& p, const WarmStart& w);
  void add_warm_set(const Problem& p);
  void equality_solution(const Problem& p);
  void add_to_factorisation(int id, bool equality, double rho);
  void drop_from_factorisation(Eigen::Index pos);
  Status dual_iterations(const Problem& p);
  void finish(const Problem& p, Status status, bool ax_is_current);
  [[nodiscard]] bool is_equality(const Problem& p, Eigen::Index k) const;

  Settings settings_;
  Eigen::Index n_ = 0;
  Eigen::Index m_ = 0;
  bool set_up_ = false;
  int iterations_ = 0;

  // Factorisation (range-space form of Goldfarb & Idnani's J = L^-T Q): H = L L', and for the q active normals N,
  // L^-1 N = V R with V (n x q, orthonormal columns) and R (q x q upper triangular). Their J1 is L^-T V; J2 is
  // never formed (J2 J2' = H^-1 - J1 J1'), so an add costs two triangular solves and O(nq), not O(n^2) rotations.
  Eigen::MatrixXd l_;
  Eigen::MatrixXd h_factored_;  // the H that l_ factorises (Settings::reuse_factorisation)
  bool factor_valid_ = false;
  bool factor_reused_ = false;
  std::chrono::steady_clock::time_point deadline_{};  // Settings::max_time_us, this solve
  Eigen::MatrixXd v_;
  Eigen::MatrixXd r_;
  Eigen::Index q_ = 0;              // active set size
  std::vector<int> active_;         // id of the constraint in R column i
  std::vector<char> active_is_eq_;  // equality (never dropped, free multiplier sign)
  std::vector<char> is_active_;     // per id (2 (n + m))
  Eigen::VectorXd mult_;            // multipliers of the active set (n + 1)
  Eigen::VectorXd x_;
  Eigen::VectorXd w_;   // L^-1 np, then its component orthogonal to V
  Eigen::VectorXd d_;   // V' L^-1 np (the new column of R)
  Eigen::VectorXd z_;   // primal step direction
  Eigen::VectorXd rr_;  // dual step direction R^-1 d
  Eigen::VectorXd tmp_n_;
  Eigen::VectorXd tmp_q_;
  Eigen::VectorXd ax_;            // A x
  Eigen::VectorXd inv_row_norm_;  // 1 / ||a_i|| (1 for a zero row), -1 until first needed in a solve
  std::vector<int> warm_ids_;     // warm-start guess, copied before anything is written
  Eigen::MatrixXd wn_;            // L^-1 np of up to n warm-start normals
  std::vector<int> wn_ids_;       // their ids
  Eigen::Index warm_count_ = 0;

  Solution solution_;
  Info info_;
  QpRecorder* recorder_ = nullptr;
  std::vector<ActiveState> warm_bounds_copy_;  // for the recorder
  std::vector<ActiveState> warm_rows_copy_;
  Eigen::VectorXd warm_x_copy_;
  bool warm_has_x_ = false;
};

}  // namespace ev4wd::qp
