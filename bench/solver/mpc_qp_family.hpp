// A condensed-MPC QP family shaped like the torque allocator's: 4 wheels x (i_d, i_q) states, 4 x (u_d, u_q)
// inputs, horizon 6 -> n = 48. The per-wheel current dynamics rotate with the electrical speed, which drifts every
// step, so H, f and A all change a little between consecutive problems. Rows: predicted current polygons
// (facets_per_wheel per wheel per step, m = 6 * 4 * facets); bounds: the voltage box on the inputs.
#pragma once

#include <Eigen/Core>
#include <random>
#include <vector>

#include "solver/qp_types.hpp"

namespace ev4wd::qp::bench {

class MpcQpFamily {
 public:
  static constexpr Eigen::Index kWheels = 4;
  static constexpr Eigen::Index kStates = 8;
  static constexpr Eigen::Index kInputs = 8;
  static constexpr Eigen::Index kHorizon = 6;
  static constexpr Eigen::Index kN = kInputs * kHorizon;

  MpcQpFamily(int facets_per_wheel, std::uint64_t seed);

  /// Advances the closed loop by one control period with the applied input (first block of the last solution) and
  /// rebuilds the QP for the new state, speed and references.
  void step(const Eigen::VectorXd& applied_input);

  [[nodiscard]] const Problem& problem() const { return problem_; }
  [[nodiscard]] Eigen::Index rows() const { return problem_.a.rows(); }

  /// The MPC warm start: the previous solution and active set shifted by one step (last step repeated).
  void shift(const Solution& previous, Eigen::VectorXd* x, std::vector<ActiveState>* bounds,
             std::vector<ActiveState>* rows) const;

 private:
  void build();

  int facets_;
  std::mt19937_64 rng_;
  long t_ = 0;
  Eigen::VectorXd x0_;      // current states (per unit)
  Eigen::VectorXd u_prev_;  // last applied input
  Eigen::VectorXd ref_;     // current references per state
  Eigen::MatrixXd a_;       // discrete dynamics (block diagonal)
  Eigen::MatrixXd b_;
  Eigen::MatrixXd phi_;    // stacked A^k
  Eigen::MatrixXd gamma_;  // stacked convolution
  Problem problem_;
};

}  // namespace ev4wd::qp::bench
