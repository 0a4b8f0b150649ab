#include "mpc_qp_family.hpp"

#include <Eigen/LU>
#include <cmath>

namespace ev4wd::qp::bench {

namespace {

constexpr double kTs_s = 1e-3;
constexpr double kDecay_1_s = 50.0;   // R / L of the current loop
constexpr double kInputGain = 500.0;  // per-unit current per per-unit voltage per second
constexpr double kCurrentMax = 1.0;   // per-unit current polygon radius
constexpr double kVoltageMax = 1.0;   // per-unit voltage box
constexpr double kInputWeight = 1e-3;
constexpr double kInputRateWeight = 1e-2;
constexpr double kPi = 3.14159265358979323846;

}  // namespace

MpcQpFamily::MpcQpFamily(int facets_per_wheel, std::uint64_t seed)
    : facets_(facets_per_wheel),
      rng_(seed),
      x0_(Eigen::VectorXd::Zero(kStates)),
      u_prev_(Eigen::VectorXd::Zero(kInputs)),
      ref_(Eigen::VectorXd::Zero(kStates)),
      a_(Eigen::MatrixXd::Zero(kStates, kStates)),
      b_(Eigen::MatrixXd::Zero(kStates, kInputs)),
      phi_(kStates * kHorizon, kStates),
      gamma_(Eigen::MatrixXd::Zero(kStates * kHorizon, kN)),
      problem_(Problem::zeros(kN, kHorizon * kWheels * facets_per_wheel)) {
  problem_.lb.setConstant(-kVoltageMax);
  problem_.ub.setConstant(kVoltageMax);
  build();
}

void MpcQpFamily::build() {
  // Electrical speed drifts (a slow speed profile), slightly different per wheel (cornering).
  const double omega = 350.0 + 250.0 * std::sin(2.0 * kPi * static_cast<double>(t_) / 3000.0);
  for (Eigen::Index w = 0; w < kWheels; ++w) {
    const double om = omega * (1.0 + 0.02 * static_cast<double>(w));
    // Exact ZOH of d/dt i = F i + g u, F = [-a w; -w -a]: A = exp(F Ts), B = F^-1 (A - I) g.
    Eigen::Matrix2d f;
    f << -kDecay_1_s, om, -om, -kDecay_1_s;
    const double decay = std::exp(-kDecay_1_s * kTs_s);
    Eigen::Matrix2d ad;
    ad << std::cos(om * kTs_s), std::sin(om * kTs_s), -std::sin(om * kTs_s), std::cos(om * kTs_s);
    ad *= decay;
    const Eigen::Matrix2d bd = f.inverse() * (ad - Eigen::Matrix2d::Identity()) * kInputGain;
    a_.block<2, 2>(2 * w, 2 * w) = ad;
    b_.block<2, 2>(2 * w, 2 * w) = bd;
  }
  // References: torque (i_q) demands change every 250 steps, some beyond the current limit; i_d slightly negative.
  if (t_ % 250 == 0) {
    std::uniform_real_distribution<double> demand(-1.3, 1.3);
    for (Eigen::Index w = 0; w < kWheels; ++w) {
      ref_(2 * w) = -0.1;
      ref_(2 * w + 1) = demand(rng_);
    }
  }
  Eigen::MatrixXd ak = Eigen::MatrixXd::Identity(kStates, kStates);
  for (Eigen::Index k = 0; k < kHorizon; ++k) {
    // Row block k is the state after k + 1 steps: A^(k+1) x0 + sum_j A^(k-j) B u_j.
    for (Eigen::Index j = 0; j <= k; ++j) {
      if (j == k) {
        gamma_.block(kStates * k, kInputs * j, kStates, kInputs) = b_;
      } else {
        gamma_.block(kStates * k, kInputs * j, kStates, kInputs) =
            a_ * gamma_.block(kStates * (k - 1), kInputs * j, kStates, kInputs);
      }
    }
    ak = a_ * ak;
    phi_.block(kStates * k, 0, kStates, kStates) = ak;
  }
  const Eigen::VectorXd free = phi_ * x0_;
  Eigen::VectorXd err = free;
  for (Eigen::Index k = 0; k < kHorizon; ++k) err.segment(kStates * k, kStates) -= ref_;
  Problem& p = problem_;
  p.h.noalias() = gamma_.transpose() * gamma_;
  p.h.diagonal().array() += kInputWeight;
  p.f.noalias() = gamma_.transpose() * err;
  // Input-rate penalty sum_k w |u_k - u_(k-1)|^2, u_(-1) the applied input.
  for (Eigen::Index k = 0; k < kHorizon; ++k) {
    for (Eigen::Index i = 0; i < kInputs; ++i) {
      const Eigen::Index c = kInputs * k + i;
      p.h(c, c) += (k + 1 < kHorizon ? 2.0 : 1.0) * kInputRateWeight;
      if (k + 1 < kHorizon) {
        p.h(c, c + kInputs) -= kInputRateWeight;
        p.h(c + kInputs, c) -= kInputRateWeight;
      }
    }
  }
  p.f.head(kInputs) -= kInputRateWeight * u_prev_;
  // Current polygons on the predicted currents: n_j' i_(k+1) <= Imax cos(pi / facets).
  Eigen::Index row = 0;
  const double radius = kCurrentMax * std::cos(kPi / facets_);
  for (Eigen::Index k = 0; k < kHorizon; ++k) {
    for (Eigen::Index w = 0; w < kWheels; ++w) {
      const Eigen::Index sd = kStates * k + 2 * w;
      for (int j = 0; j < facets_; ++j) {
        const double angle = 2.0 * kPi * (j + 0.5) / facets_;
        const double cd = std::cos(angle);
        const double cq = std::sin(angle);
        p.a.row(row) = cd * gamma_.row(sd) + cq * gamma_.row(sd + 1);
        p.u(row) = radius - (cd * free(sd) + cq * free(sd + 1));
        ++row;
      }
    }
  }
}

void MpcQpFamily::step(const Eigen::VectorXd& applied_input) {
  std::normal_distribution<double> noise(0.0, 0.002);
  x0_ = a_ * x0_ + b_ * applied_input;
  for (Eigen::Index i = 0; i < kStates; ++i) x0_(i) += noise(rng_);
  u_prev_ = applied_input;
  ++t_;
  build();
}

void MpcQpFamily::shift(const Solution& prev, Eigen::VectorXd* x, std::vector<ActiveState>* bounds,
                        std::vector<ActiveState>* rows) const {
  const Eigen::Index rows_per_step = kWheels * facets_;
  x->head(kN - kInputs) = prev.x.tail(kN - kInputs);
  x->tail(kInputs) = prev.x.tail(kInputs);
  for (Eigen::Index c = 0; c < kN; ++c) {
    const Eigen::Index from = c + kInputs < kN ? c + kInputs : c;
    (*bounds)[static_cast<std::size_t>(c)] = prev.bound_state[static_cast<std::size_t>(from)];
  }
  const Eigen::Index m = rows_per_step * kHorizon;
  for (Eigen::Index r = 0; r < m; ++r) {
    const Eigen::Index from = r + rows_per_step < m ? r + rows_per_step : r;
    (*rows)[static_cast<std::size_t>(r)] = prev.row_state[static_cast<std::size_t>(from)];
  }
}

}  // namespace ev4wd::qp::bench
