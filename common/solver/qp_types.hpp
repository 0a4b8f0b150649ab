// Plain data of the dense convex QP solver (docs/qp-solver.md): problem, settings, warm start, solution, info and
// the two result enums (data / setup errors apart from solve statuses, as in OSQP).
//
//   minimise 0.5 x'Hx + f'x  subject to  lb <= x <= ub  and  l <= A x <= u,   H symmetric positive definite.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

namespace ev4wd::qp {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// Problem data, owned by the caller. Each control step overwrites the values in place (same sizes: no allocation).
/// Infinite bounds (+-kInf) switch a side off; l == u (or lb == ub) is an equality.
struct Problem {
  Eigen::MatrixXd h;   ///< n x n symmetric positive definite Hessian (both triangles are read for the symmetry check)
  Eigen::VectorXd f;   ///< n linear cost
  Eigen::MatrixXd a;   ///< m x n general constraint rows (m may be 0)
  Eigen::VectorXd l;   ///< m lower row bounds, may be -kInf
  Eigen::VectorXd u;   ///< m upper row bounds, may be +kInf
  Eigen::VectorXd lb;  ///< n lower variable bounds, may be -kInf
  Eigen::VectorXd ub;  ///< n upper variable bounds, may be +kInf

  /// Allocates every member for n variables and m rows: H = I, f = 0, A = 0, all bounds infinite.
  static Problem zeros(Eigen::Index n, Eigen::Index m);
};

/// Which side of a constraint is active (in the solution) or guessed active (in a warm start).
enum class ActiveState : std::int8_t { kInactive = 0, kLower = 1, kUpper = 2, kEquality = 3 };

/// Warm start: views of caller-owned data, read at the start of solve() only (they may alias the solver's own
/// previous Solution). Empty spans / null x mean "none". If active states are given they are used; otherwise, if x is
/// given, the constraints active at x (within Settings::warm_start_active_tol) are the guess.
struct WarmStart {
  const Eigen::VectorXd* x = nullptr;   ///< primal guess, size n, or null
  std::span<const ActiveState> bounds;  ///< size n or empty
  std::span<const ActiveState> rows;    ///< size m or empty
};

/// Solver settings, validated by Solver::setup(). Tolerances are dimensionless or in the units of the data.
struct Settings {
  /// Cap on active-set changes (each add or drop of a constraint is one iteration). Deterministic, > 0.
  int max_iterations = 1000;
  /// Primal feasibility: a constraint counts as satisfied when its violation divided by its row norm (the distance to
  /// the constraint plane) is <= tol_primal. > 0.
  double tol_primal = 1e-9;
  /// Stationarity: ||Hx + f + A'y + z||_inf <= tol_dual * (1 + ||Hx||_inf + ||f||_inf + ||A'y||_inf + ||z||_inf)
  /// for status kSolved; a larger residual gives kInaccurate. > 0.
  double tol_dual = 1e-9;
  /// Linear dependence: a constraint whose normal, in the metric of H^-1, is within tol_rank (relative) of the span
  /// of the active normals is not added. In (0, 1).
  double tol_rank = 1e-10;
  /// Positive definiteness: Cholesky pivot L_jj^2 must exceed tol_pd * max_i H_ii. In (0, 1).
  double tol_pd = 1e-13;
  /// Relative asymmetry |H_ij - H_ji| <= tol_symmetry * max|H| is accepted (the lower triangle is used). >= 0.
  double tol_symmetry = 1e-10;
  /// Primal warm start only: constraints whose distance at x is <= this are guessed active. >= 0.
  double warm_start_active_tol = 1e-7;
  /// Check that the data are finite, symmetric and the bounds ordered on every solve (O(n^2 + mn)).
  bool check_data = true;
  /// Wall-clock budget of one solve in microseconds, checked before every active-set change; when it is spent the
  /// solve ends with Status::kTimeLimit (x is the last iterate, not feasible). 0: no budget (deterministic). >= 0.
  double max_time_us = 0.0;
  /// Keep the Cholesky factor of H when the next solve's H is bitwise equal to the last factorised one (one O(n^2)
  /// comparison, usually decided by the first entries; the factor and the answer are exactly those of a
  /// refactorisation).
  bool reuse_factorisation = true;
  /// Fill Info::phases (a few clock reads per solve; for profiling).
  bool time_phases = false;
};

/// Why setup() or solve() refused to run. Never thrown.
enum class Error : std::int8_t {
  kOk = 0,
  kInvalidSettings,      ///< a Settings field is out of range (setup)
  kInvalidDimension,     ///< n < 1 or m < 0 (setup)
  kNotSetUp,             ///< solve() before a successful setup()
  kDimensionMismatch,    ///< data or warm start sizes differ from setup(n, m)
  kNonFiniteData,        ///< NaN or inf in H, f or A, or NaN in a bound
  kInvalidBounds,        ///< l > u, lb > ub, a lower bound of +inf or an upper bound of -inf
  kNotSymmetric,         ///< H is not symmetric within tol_symmetry
  kNotPositiveDefinite,  ///< H is not (numerically) positive definite
};

/// How solve() ended (only meaningful when solve() returned Error::kOk).
enum class Status : std::int8_t {
  kSolved = 0,     ///< optimal within tol_primal and tol_dual
  kInaccurate,     ///< optimal active set found, but the stationarity residual exceeds tol_dual
  kInfeasible,     ///< the constraints are contradictory (x is the last iterate)
  kMaxIterations,  ///< max_iterations reached (x is the last iterate, not feasible)
  kTimeLimit,      ///< Settings::max_time_us spent (x is the last iterate, not feasible)
};

/// Where a solve's wall time went, in microseconds (Settings::time_phases; zero otherwise).
struct PhaseTimes {
  double check_us = 0.0;       ///< data checks (Settings::check_data)
  double factorise_us = 0.0;   ///< Cholesky of H (0 when the factor was reused)
  double warm_set_us = 0.0;    ///< adding the warm-start active set, first equality solution and its drops
  double iterations_us = 0.0;  ///< the dual iterations (including the final primal feasibility scan)
  double finish_us = 0.0;      ///< duals, objective, KKT residual and violation of the answer
};

/// Primal-dual solution. KKT: Hx + f + A'y + z = 0 with y_i >= 0 at an active upper side, <= 0 at an active lower
/// side, 0 when inactive (same for z and the variable bounds).
struct Solution {
  Eigen::VectorXd x;                     ///< n primal
  Eigen::VectorXd y;                     ///< m row duals
  Eigen::VectorXd z;                     ///< n bound duals
  std::vector<ActiveState> bound_state;  ///< n final active set of the bounds (feeds the next WarmStart)
  std::vector<ActiveState> row_state;    ///< m final active set of the rows
};

struct Info {
  Status status = Status::kSolved;
  int iterations = 0;                 ///< active-set changes (adds + drops)
  int active_constraints = 0;         ///< size of the final active set
  double objective = 0.0;             ///< 0.5 x'Hx + f'x at the returned x
  double max_violation = 0.0;         ///< max absolute bound / row violation at x (data units)
  double dual_residual = 0.0;         ///< ||Hx + f + A'y + z||_inf
  bool factorisation_reused = false;  ///< H was bitwise the last factorised one (Settings::reuse_factorisation)
  PhaseTimes phases;                  ///< Settings::time_phases
};

[[nodiscard]] std::string_view to_string(Error error);
[[nodiscard]] std::string_view to_string(Status status);
/// Inverse of to_string(Status); returns false if the text is not a status name.
bool status_from_string(std::string_view text, Status* status);
[[nodiscard]] Error validate(const Settings& settings);

}  // namespace ev4wd::qp
