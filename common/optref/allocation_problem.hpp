// The loss-minimising steady-state torque allocation at one operating point (straight running, all four wheels at
// omega_m = vx / R): plain data for the vehicle, the demand, and each motor's steady state as affine maps of its
// magnetising currents. No Ipopt here; the solver is in allocation_solver.hpp.
//
// Conventions: amplitude-invariant d-q (torque and power carry 1.5, as in model/pmsm.hpp); wheels 0..3 = FL, FR,
// RL, RR; Mz = (d / 2R)(-T_FL + T_FR - T_RL + T_RR) (seed 000 eq. 7).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>

#include "model/inverter_loss.hpp"
#include "model/pmsm.hpp"

namespace ev4wd::optref {

inline constexpr std::size_t kWheels = 4;
/// Sign of each wheel's torque in the yaw moment, seed 000 eq. 7 (FL, FR, RL, RR).
inline constexpr std::array<double, kWheels> kYawSign{-1.0, 1.0, -1.0, 1.0};
/// Smoothing of the current amplitude in the inverter loss, sqrt(|i|^2 + eps^2): at most k1 eps (0.003 W for
/// vehicle-a-inv) above the unsmoothed loss.
inline constexpr double kInverterSmoothingA = 1e-3;

/// What the optimiser needs to know about the vehicle. Plain data so that a parameter file can fill it.
struct VehicleSetup {
  std::array<DriveParams, kWheels> drives{};  ///< motor + inverter (incl. series resistance) per wheel
  double wheel_radius_m = 0.298;
  double track_m = 1.48;
  std::array<double, kWheels> fz_n{};  ///< vertical load per wheel (friction limit only)
  double mu = 1.0;                     ///< road adhesion (friction limit only)
  bool friction_limit = true;          ///< add |T_j / R| <= mu Fz_j
  /// Total loss (docs/optref.md, "Total loss"): add each tire's slip power F_j^2 v / C_j, C_j = p_kx1 Fz_j (the
  /// initial slip stiffness at the static load), to the objective. The inverter's losses are always in it
  /// (InverterParams::losses; zero for a lossless power stage).
  bool tire_slip = false;
  double slip_stiffness_per_n = 22.303;  ///< p_kx1 of the tire (TireParams)
  double slip_speed_floor_m_s = 0.5;     ///< the tire's slip denominator floor (VehicleParams)
  double wheel_inertia_kg_m2 = 1.0;      ///< per wheel (VehicleParams): torque that does not reach the tire
  double rolling_coefficient = 0.010;    ///< the rolling-resistance moment f_r Fz R acts on the wheel (VehicleParams)
};

/// The operating point: vehicle speed and the two demands of seed 000's upper controller.
struct Demand {
  double speed_m_s = 0.0;
  double fx_n = 0.0;   ///< total longitudinal force sum T_j / R
  double mz_nm = 0.0;  ///< yaw moment, eq. 7
  /// Vehicle acceleration (tire slip only): the tires carry F_j = (T_j - J a / R - f_r Fz_j R) / R, the rest of
  /// the torque accelerates the wheel and overcomes its rolling-resistance moment (model/vehicle.cpp).
  double accel_m_s2 = 0.0;
};

/// Per-wheel magnetising currents, the decision variables: x = (i_dt_FL, i_qt_FL, i_dt_FR, i_qt_FR, ...).
using Currents = Eigen::Matrix<double, 2 * kWheels, 1>;

/// One motor in steady state at a fixed speed. Everything is affine in x = (i_dt, i_qt) (models.md: v_dm, v_qm are
/// affine at d/dt = 0, the iron-loss currents are v_m / Rf, u = R i + v_m): stator current i = A_i x + b_i and
/// terminal voltage u = A_u x + b_u. The maps are read off PmsmCircuit::steady_state (the single source of truth)
/// at x = 0 and the two unit vectors, which is exact for an affine function.
struct MotorSteadyState {
  using Vec2 = Eigen::Vector2d;
  using Mat2 = Eigen::Matrix2d;

  Mat2 a_i = Mat2::Zero();
  Vec2 b_i = Vec2::Zero();
  Mat2 a_u = Mat2::Zero();
  Vec2 b_u = Vec2::Zero();
  double kt_nm_a = 0.0;   ///< 1.5 pn psi_f
  double kr_nm_a2 = 0.0;  ///< 1.5 pn (Ld - Lq), reluctance torque coefficient
  double i_max_a = 0.0;
  double u_max_v = 0.0;
  double omega_m_rad_s = 0.0;  ///< the mechanical speed the maps were read at
  double power_max_w = 0.0;    ///< mechanical power limit (MotorParams::power_max_w), 0 = none
  /// Inverter loss P_inv = k0 + k1 I + k2 I^2 + (k3 + k4 I) P_in (model/inverter_loss.hpp), I = |i| smoothed as
  /// sqrt(|i|^2 + eps^2) (kInverterSmoothingA) so that Ipopt sees a twice-differentiable function.
  InverterLossCoefficients inverter{};
  bool has_inverter_loss = false;
  /// Tire slip power c (T - tau)^2 with c = v / (R^2 C) (VehicleSetup::tire_slip), 0 = off; tau = J a / R +
  /// f_r Fz R the torque that accelerates the wheel and rolls it, so that T - tau = F R is the tire's.
  double slip_coefficient = 0.0;
  double slip_torque_offset_nm = 0.0;

  [[nodiscard]] static MotorSteadyState at(const PmsmCircuit& circuit, double omega_m_rad_s);

  [[nodiscard]] Vec2 current(const Vec2& x) const { return a_i * x + b_i; }
  [[nodiscard]] Vec2 voltage(const Vec2& x) const { return a_u * x + b_u; }

  /// P_in = 1.5 u . i (quadratic); gradient 1.5 (A_u^T i + A_i^T u); Hessian 1.5 (A_u^T A_i + A_i^T A_u).
  [[nodiscard]] double power_w(const Vec2& x) const;
  [[nodiscard]] Vec2 power_gradient(const Vec2& x) const;
  [[nodiscard]] Mat2 power_hessian() const;

  /// The objective of one motor: P_in plus the inverter loss plus the tire slip power (W), with its gradient and
  /// Hessian (exact, docs/optref.md "Total loss"). Equal to power_w() (bit for bit) without inverter loss and slip.
  [[nodiscard]] double total_power_w(const Vec2& x) const;
  [[nodiscard]] Vec2 total_power_gradient(const Vec2& x) const;
  [[nodiscard]] Mat2 total_power_hessian(const Vec2& x) const;
  /// Inverter loss alone, and the slip power alone (W), with the unsmoothed |i| (reporting).
  [[nodiscard]] double inverter_loss_w(const Vec2& x) const;
  [[nodiscard]] double slip_power_w(const Vec2& x) const;

  /// T = kt i_qt + kr i_dt i_qt (seed 000 eq. 11, bilinear); gradient (kr i_qt, kt + kr i_dt); Hessian kr [0 1; 1 0].
  [[nodiscard]] double torque_nm(const Vec2& x) const;
  [[nodiscard]] Vec2 torque_gradient(const Vec2& x) const;
  [[nodiscard]] Mat2 torque_hessian() const;

  /// Normalised limits, <= 1 when satisfied: |i|^2 / i_max^2 and |u|^2 / u_max^2 with gradients and Hessians
  /// 2 A^T (A x + b) / lim^2 and 2 A^T A / lim^2.
  [[nodiscard]] double current_ratio2(const Vec2& x) const;
  [[nodiscard]] Vec2 current_ratio2_gradient(const Vec2& x) const;
  [[nodiscard]] Mat2 current_ratio2_hessian() const;
  [[nodiscard]] double voltage_ratio2(const Vec2& x) const;
  [[nodiscard]] Vec2 voltage_ratio2_gradient(const Vec2& x) const;
  [[nodiscard]] Mat2 voltage_ratio2_hessian() const;

  /// The limit |T w_m| <= P_max applies: P_max > 0 and w_m > 1e-9 (PmsmCircuit::torque_limits' rule).
  [[nodiscard]] bool has_power_limit() const { return power_max_w > 0.0 && std::abs(omega_m_rad_s) > 1e-9; }
  /// P_max / |w_m|, the power-limited torque (N m); only with has_power_limit().
  [[nodiscard]] double power_limited_torque_nm() const { return power_max_w / std::abs(omega_m_rad_s); }
  /// Normalised mechanical shaft power T w_m / P_max (the model's p_mech_w over the limit), in [-1, 1] when
  /// satisfied; T is the magnetising-current torque above, so gradient (w_m / P_max) dT and Hessian
  /// (w_m / P_max) kr [0 1; 1 0]. 0 without a limit.
  [[nodiscard]] double power_ratio(const Vec2& x) const;
  [[nodiscard]] Vec2 power_ratio_gradient(const Vec2& x) const;
  [[nodiscard]] Mat2 power_ratio_hessian() const;
};

/// Everything the solver needs, built once per operating point.
struct AllocationProblem {
  Demand demand;
  double omega_m_rad_s = 0.0;
  double wheel_radius_m = 0.0;
  double track_m = 0.0;
  std::array<MotorSteadyState, kWheels> motors{};
  bool friction_limit = false;
  std::array<double, kWheels> friction_torque_nm{};  ///< mu Fz_j R, when friction_limit
  bool power_limit = false;                          ///< some motor has_power_limit(): the solver adds the power rows

  /// Demanded sum of wheel torques R Fx and of signed wheel torques 2 R Mz / d (the two equality constraints).
  [[nodiscard]] double total_torque_demand_nm() const { return wheel_radius_m * demand.fx_n; }
  [[nodiscard]] double yaw_torque_demand_nm() const { return 2.0 * wheel_radius_m * demand.mz_nm / track_m; }
  [[nodiscard]] static Eigen::Vector2d motor_x(const Currents& x, std::size_t wheel) {
    return x.segment<2>(static_cast<Eigen::Index>(2 * wheel));
  }
};

/// Builds the problem; throws std::invalid_argument on bad data (non-positive radius, track, limits; negative
/// speed; non-positive mu or Fz with the friction limit on; non-finite demand).
[[nodiscard]] AllocationProblem make_problem(const VehicleSetup& vehicle, const Demand& demand);

/// The start point: the demand split equally (|T_j| equal, signs of eq. 7), i_dt = 0, i_qt = T / kt clamped to
/// 95 % of i_max. Also the "equal split" baseline the optimum is compared with.
[[nodiscard]] Currents equal_split_currents(const AllocationProblem& problem);

/// The objective at x: total input power of the four motors, plus inverter losses and tire slip power where the
/// problem has them.
[[nodiscard]] double total_power_w(const AllocationProblem& problem, const Currents& x);

}  // namespace ev4wd::optref
