#include "optref/allocation_problem.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ev4wd::optref {

MotorSteadyState MotorSteadyState::at(const PmsmCircuit& circuit, double omega_m_rad_s) {
  const PmsmOperatingPoint p0 = circuit.steady_state(0.0, 0.0, omega_m_rad_s);
  const PmsmOperatingPoint pd = circuit.steady_state(1.0, 0.0, omega_m_rad_s);
  const PmsmOperatingPoint pq = circuit.steady_state(0.0, 1.0, omega_m_rad_s);
  MotorSteadyState m;
  m.b_i << p0.i_d_a, p0.i_q_a;
  m.b_u << p0.u_d_v, p0.u_q_v;
  m.a_i << pd.i_d_a - p0.i_d_a, pq.i_d_a - p0.i_d_a, pd.i_q_a - p0.i_q_a, pq.i_q_a - p0.i_q_a;
  m.a_u << pd.u_d_v - p0.u_d_v, pq.u_d_v - p0.u_d_v, pd.u_q_v - p0.u_q_v, pq.u_q_v - p0.u_q_v;
  const MotorParams& mp = circuit.motor();
  m.kt_nm_a = 1.5 * mp.pole_pairs * mp.psi_f_wb;
  m.kr_nm_a2 = 1.5 * mp.pole_pairs * (mp.ld_h - mp.lq_h);
  m.i_max_a = mp.i_max_a;
  m.u_max_v = circuit.inverter().u_max_v();
  m.omega_m_rad_s = omega_m_rad_s;
  m.power_max_w = mp.power_max_w;
  m.has_inverter_loss = !circuit.inverter().losses.lossless();
  if (m.has_inverter_loss) {
    m.inverter = inverter_loss_coefficients(circuit.inverter().losses, circuit.inverter().vdc_v);
  }
  return m;
}

double MotorSteadyState::inverter_loss_w(const Vec2& x) const {
  return has_inverter_loss ? inverter.loss_w(current(x).norm(), power_w(x)) : 0.0;
}

double MotorSteadyState::slip_power_w(const Vec2& x) const {
  const double t = torque_nm(x) - slip_torque_offset_nm;
  return slip_coefficient * t * t;
}

double MotorSteadyState::total_power_w(const Vec2& x) const {
  double p = power_w(x);
  if (has_inverter_loss) {
    const double s = std::sqrt(current(x).squaredNorm() + kInverterSmoothingA * kInverterSmoothingA);
    p += inverter.k0_w + inverter.k1_w_per_a * s + inverter.k2_w_per_a2 * current(x).squaredNorm() +
         (inverter.k3 + inverter.k4_per_a * s) * power_w(x);
  }
  if (slip_coefficient != 0.0) {
    p += slip_power_w(x);
  }
  return p;
}

MotorSteadyState::Vec2 MotorSteadyState::total_power_gradient(const Vec2& x) const {
  const Vec2 gp = power_gradient(x);
  Vec2 g = gp;
  if (has_inverter_loss) {
    // I2 = |i|^2, s = sqrt(I2 + eps^2): ds = dI2 / (2 s).
    const Vec2 i = current(x);
    const double s = std::sqrt(i.squaredNorm() + kInverterSmoothingA * kInverterSmoothingA);
    const Vec2 gi2 = 2.0 * a_i.transpose() * i;
    const Vec2 gs = gi2 / (2.0 * s);
    const InverterLossCoefficients& k = inverter;
    g += (k.k1_w_per_a + k.k4_per_a * power_w(x)) * gs + k.k2_w_per_a2 * gi2 + (k.k3 + k.k4_per_a * s) * gp;
  }
  if (slip_coefficient != 0.0) {
    g += 2.0 * slip_coefficient * (torque_nm(x) - slip_torque_offset_nm) * torque_gradient(x);
  }
  return g;
}

MotorSteadyState::Mat2 MotorSteadyState::total_power_hessian(const Vec2& x) const {
  const Mat2 hp = power_hessian();
  Mat2 h = hp;
  if (has_inverter_loss) {
    const Vec2 i = current(x);
    const double s = std::sqrt(i.squaredNorm() + kInverterSmoothingA * kInverterSmoothingA);
    const Vec2 gi2 = 2.0 * a_i.transpose() * i;
    const Mat2 hi2 = 2.0 * a_i.transpose() * a_i;
    const Vec2 gs = gi2 / (2.0 * s);
    const Mat2 hs = hi2 / (2.0 * s) - gi2 * gi2.transpose() / (4.0 * s * s * s);
    const Vec2 gp = power_gradient(x);
    const InverterLossCoefficients& k = inverter;
    h += k.k1_w_per_a * hs + k.k2_w_per_a2 * hi2 + k.k3 * hp +
         k.k4_per_a * (power_w(x) * hs + s * hp + gs * gp.transpose() + gp * gs.transpose());
  }
  if (slip_coefficient != 0.0) {
    const Vec2 gt = torque_gradient(x);
    h += 2.0 * slip_coefficient * (gt * gt.transpose() + (torque_nm(x) - slip_torque_offset_nm) * torque_hessian());
  }
  return h;
}

double MotorSteadyState::power_w(const Vec2& x) const {
  return 1.5 * voltage(x).dot(current(x));
}

MotorSteadyState::Vec2 MotorSteadyState::power_gradient(const Vec2& x) const {
  return 1.5 * (a_u.transpose() * current(x) + a_i.transpose() * voltage(x));
}

MotorSteadyState::Mat2 MotorSteadyState::power_hessian() const {
  return 1.5 * (a_u.transpose() * a_i + a_i.transpose() * a_u);
}

double MotorSteadyState::torque_nm(const Vec2& x) const {
  return (kt_nm_a + kr_nm_a2 * x(0)) * x(1);
}

MotorSteadyState::Vec2 MotorSteadyState::torque_gradient(const Vec2& x) const {
  return Vec2(kr_nm_a2 * x(1), kt_nm_a + kr_nm_a2 * x(0));
}

MotorSteadyState::Mat2 MotorSteadyState::torque_hessian() const {
  Mat2 h;
  h << 0.0, kr_nm_a2, kr_nm_a2, 0.0;
  return h;
}

double MotorSteadyState::current_ratio2(const Vec2& x) const {
  return current(x).squaredNorm() / (i_max_a * i_max_a);
}

MotorSteadyState::Vec2 MotorSteadyState::current_ratio2_gradient(const Vec2& x) const {
  return 2.0 * a_i.transpose() * current(x) / (i_max_a * i_max_a);
}

MotorSteadyState::Mat2 MotorSteadyState::current_ratio2_hessian() const {
  return 2.0 * a_i.transpose() * a_i / (i_max_a * i_max_a);
}

double MotorSteadyState::voltage_ratio2(const Vec2& x) const {
  return voltage(x).squaredNorm() / (u_max_v * u_max_v);
}

MotorSteadyState::Vec2 MotorSteadyState::voltage_ratio2_gradient(const Vec2& x) const {
  return 2.0 * a_u.transpose() * voltage(x) / (u_max_v * u_max_v);
}

MotorSteadyState::Mat2 MotorSteadyState::voltage_ratio2_hessian() const {
  return 2.0 * a_u.transpose() * a_u / (u_max_v * u_max_v);
}

double MotorSteadyState::power_ratio(const Vec2& x) const {
  return has_power_limit() ? omega_m_rad_s / power_max_w * torque_nm(x) : 0.0;
}

MotorSteadyState::Vec2 MotorSteadyState::power_ratio_gradient(const Vec2& x) const {
  return has_power_limit() ? Vec2(omega_m_rad_s / power_max_w * torque_gradient(x)) : Vec2::Zero();
}

MotorSteadyState::Mat2 MotorSteadyState::power_ratio_hessian() const {
  return has_power_limit() ? Mat2(omega_m_rad_s / power_max_w * torque_hessian()) : Mat2::Zero();
}

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) {
    throw std::invalid_argument("optref: " + what);
  }
}

}  // namespace

AllocationProblem make_problem(const VehicleSetup& vehicle, const Demand& demand) {
  require(std::isfinite(vehicle.wheel_radius_m) && vehicle.wheel_radius_m > 0.0, "wheel radius must be > 0");
  require(std::isfinite(vehicle.track_m) && vehicle.track_m > 0.0, "track must be > 0");
  require(std::isfinite(demand.speed_m_s) && demand.speed_m_s >= 0.0, "speed must be finite and >= 0");
  require(std::isfinite(demand.fx_n) && std::isfinite(demand.mz_nm) && std::isfinite(demand.accel_m_s2),
          "demand must be finite");
  AllocationProblem p;
  p.demand = demand;
  p.wheel_radius_m = vehicle.wheel_radius_m;
  p.track_m = vehicle.track_m;
  p.omega_m_rad_s = demand.speed_m_s / vehicle.wheel_radius_m;
  p.friction_limit = vehicle.friction_limit;
  for (std::size_t j = 0; j < kWheels; ++j) {
    const DriveParams& d = vehicle.drives[j];
    require(d.motor.i_max_a > 0.0 && d.inverter.vdc_v > 0.0, "current limit and DC bus must be > 0");
    require(d.motor.pole_pairs > 0 && d.motor.psi_f_wb > 0.0, "pole pairs and flux linkage must be > 0");
    require(d.motor.power_max_w >= 0.0, "power limit must be >= 0 (0 = none)");
    p.motors[j] = MotorSteadyState::at(PmsmCircuit(d.motor, d.inverter), p.omega_m_rad_s);
    p.power_limit = p.power_limit || p.motors[j].has_power_limit();
    if (vehicle.tire_slip) {
      // Slip velocity w R - v = F v / C at the initial slip stiffness C = p_kx1 Fz (linear tire), so the slip
      // power F (w R - v) = T^2 v / (R^2 C); v floored as the tire's slip denominator is.
      require(vehicle.fz_n[j] > 0.0 && vehicle.slip_stiffness_per_n > 0.0, "tire slip needs Fz > 0 and p_kx1 > 0");
      const double v = std::max(demand.speed_m_s, vehicle.slip_speed_floor_m_s);
      p.motors[j].slip_coefficient =
          v / (vehicle.wheel_radius_m * vehicle.wheel_radius_m * vehicle.slip_stiffness_per_n * vehicle.fz_n[j]);
      const double rolling_nm =
          demand.speed_m_s > 0.05 ? vehicle.rolling_coefficient * vehicle.fz_n[j] * vehicle.wheel_radius_m : 0.0;
      p.motors[j].slip_torque_offset_nm =
          vehicle.wheel_inertia_kg_m2 * demand.accel_m_s2 / vehicle.wheel_radius_m + rolling_nm;
    }
    if (vehicle.friction_limit) {
      require(vehicle.mu > 0.0 && vehicle.fz_n[j] > 0.0, "friction limit needs mu > 0 and Fz > 0");
      p.friction_torque_nm[j] = vehicle.mu * vehicle.fz_n[j] * vehicle.wheel_radius_m;
    }
  }
  return p;
}

Currents equal_split_currents(const AllocationProblem& problem) {
  Currents x = Currents::Zero();
  for (std::size_t j = 0; j < kWheels; ++j) {
    const double t_nm = 0.25 * (problem.total_torque_demand_nm() + kYawSign[j] * problem.yaw_torque_demand_nm());
    const MotorSteadyState& m = problem.motors[j];
    const double i_lim = 0.95 * m.i_max_a;
    x(static_cast<Eigen::Index>(2 * j + 1)) = std::clamp(t_nm / m.kt_nm_a, -i_lim, i_lim);
  }
  return x;
}

double total_power_w(const AllocationProblem& problem, const Currents& x) {
  double p = 0.0;
  for (std::size_t j = 0; j < kWheels; ++j) {
    p += problem.motors[j].total_power_w(AllocationProblem::motor_x(x, j));
  }
  return p;
}

}  // namespace ev4wd::optref
