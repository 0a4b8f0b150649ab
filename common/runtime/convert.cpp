#include "runtime/convert.hpp"

#include "alloc/strategy.hpp"

namespace ev4wd::svc {

ev4wd_CommandMode to_idl(WheelMode m) {
  switch (m) {
    case WheelMode::kTorque:
      return ev4wd_MODE_TORQUE;
    case WheelMode::kVoltage:
      return ev4wd_MODE_VOLTAGE;
    case WheelMode::kSafe:
      break;
  }
  return ev4wd_MODE_SAFE;
}

WheelMode to_component(ev4wd_CommandMode m) {
  return m == ev4wd_MODE_TORQUE ? WheelMode::kTorque
                                : (m == ev4wd_MODE_VOLTAGE ? WheelMode::kVoltage : WheelMode::kSafe);
}

WheelCommandIn to_component(const ev4wd_WheelCommand& c) {
  WheelCommandIn in;
  in.mode = to_component(c.mode);
  in.torque_nm = c.torque_nm;
  in.u_d_v = c.u_d_v;
  in.u_q_v = c.u_q_v;
  return in;
}

ev4wd_WheelCommand to_idl(const WheelCommandIn& c, std::size_t wheel, std::uint64_t step) {
  ev4wd_WheelCommand s{};
  s.wheel = static_cast<std::uint16_t>(wheel);
  s.step = step;
  s.mode = to_idl(c.mode);
  s.torque_nm = c.torque_nm;
  s.u_d_v = c.u_d_v;
  s.u_q_v = c.u_q_v;
  return s;
}

ev4wd_AllocatorStatus to_idl(const AllocationOutput& a, std::uint64_t step) {
  ev4wd_AllocatorStatus st{};
  st.step = step;
  st.status = a.status;
  st.solve_time_us = a.solve_time_us;
  st.iterations = static_cast<std::uint32_t>(a.iterations);
  st.fx_unallocated_n = a.fx_unallocated_n;
  st.mz_unallocated_nm = a.mz_unallocated_nm;
  for (std::size_t w = 0; w < kWheels; ++w) {
    st.torque_planned_nm[w] = a.torque_planned_nm[w];
  }
  st.solved = a.solved;
  return st;
}

ev4wd_WheelState to_idl(const WheelUnitState& state, const WheelStepOutput& o, const TorqueLimits& limits,
                        std::size_t wheel, std::uint64_t step, double omega_m_rad_s, double ts_s) {
  ev4wd_WheelState s{};
  s.wheel = static_cast<std::uint16_t>(wheel);
  s.step = step;
  s.i_d_a = state.i_d_meas_a;
  s.i_q_a = state.i_q_meas_a;
  s.i_dt_a = state.motor.i_dt_a;
  s.i_qt_a = state.motor.i_qt_a;
  s.torque_nm = state.torque_mean_nm;
  s.omega_m_rad_s = omega_m_rad_s;
  const double e_dc_j = stage::dc_bus_energy_j(o);  // as Simulation::step books it
  s.p_in_w = e_dc_j / ts_s;
  s.p_copper_w = o.motor.e_copper_j / ts_s;
  s.p_iron_w = o.motor.e_iron_j / ts_s;
  s.p_series_w = o.motor.e_series_j / ts_s;
  s.torque_max_nm = limits.max_nm;
  s.torque_min_nm = limits.min_nm;
  s.health = o.health;
  s.rejected_commands = static_cast<std::uint32_t>(state.rejected_commands);
  s.u_d_v = o.applied.u_d_v;
  s.u_q_v = o.applied.u_q_v;
  s.e_in_j = e_dc_j;
  s.e_inverter_j = o.motor.e_inverter_j;
  s.e_copper_j = o.motor.e_copper_j;
  s.e_series_j = o.motor.e_series_j;
  s.e_iron_j = o.motor.e_iron_j;
  s.e_mech_j = o.motor.e_mech_j;
  s.e_magnetic_change_j = o.motor.e_magnetic_change_j;
  return s;
}

ev4wd_VehicleState to_idl(const stage::VehicleMeasurement& m, std::uint64_t step, double t_s, double steer_rad) {
  ev4wd_VehicleState v{};
  v.step = step;
  v.t_s = t_s;
  v.x_m = m.state.x_m;
  v.y_m = m.state.y_m;
  v.yaw_rad = m.state.yaw_rad;
  v.vx_m_s = m.state.vx_m_s;
  v.vy_m_s = m.state.vy_m_s;
  v.yaw_rate_rad_s = m.state.yaw_rate_rad_s;
  v.ax_m_s2 = m.state.ax_m_s2;
  v.ay_m_s2 = m.state.ay_m_s2;
  v.steer_rad = steer_rad;
  for (std::size_t w = 0; w < kWheels; ++w) {
    v.omega_rad_s[w] = m.state.omega_rad_s[w];
    v.fz_n[w] = m.fz_n[w];
    v.fx_n[w] = m.last_contact.fx_n[w];
    v.fy_n[w] = m.last_contact.fy_n[w];
    v.slip_ratio[w] = m.last_contact.kappa[w];
    v.slip_angle_rad[w] = m.last_contact.alpha_rad[w];
  }
  return v;
}

ev4wd_PlantStep to_idl(const VehicleStepResult& p, std::uint64_t step, double kinetic_after_j, double kinetic_start_j) {
  ev4wd_PlantStep ps{};
  ps.step = step;
  for (std::size_t w = 0; w < kWheels; ++w) {
    ps.fz_n[w] = p.contact.fz_n[w];
    ps.fx_n[w] = p.contact.fx_n[w];
    ps.fy_n[w] = p.contact.fy_n[w];
    ps.slip_ratio[w] = p.contact.kappa[w];
    ps.slip_angle_rad[w] = p.contact.alpha_rad[w];
  }
  ps.e_drive_j = p.e_drive_j;
  ps.e_slip_long_j = p.e_slip_long_j;
  ps.e_slip_lat_j = p.e_slip_lat_j;
  ps.e_drag_j = p.e_drag_j;
  ps.e_rolling_j = p.e_rolling_j;
  ps.kinetic_after_j = kinetic_after_j;
  ps.kinetic_start_j = kinetic_start_j;
  return ps;
}

VehicleState to_model(const ev4wd_VehicleState& s) {
  VehicleState m;
  m.x_m = s.x_m;
  m.y_m = s.y_m;
  m.yaw_rad = s.yaw_rad;
  m.vx_m_s = s.vx_m_s;
  m.vy_m_s = s.vy_m_s;
  m.yaw_rate_rad_s = s.yaw_rate_rad_s;
  for (std::size_t w = 0; w < kWheels; ++w) {
    m.omega_rad_s[w] = s.omega_rad_s[w];
  }
  m.ax_m_s2 = s.ax_m_s2;
  m.ay_m_s2 = s.ay_m_s2;
  return m;
}

stage::VehicleMeasurement to_measurement(const ev4wd_VehicleState& s) {
  stage::VehicleMeasurement m;
  m.state = to_model(s);
  for (std::size_t w = 0; w < kWheels; ++w) {
    m.fz_n[w] = s.fz_n[w];
    m.last_contact.fx_n[w] = s.fx_n[w];
    m.last_contact.fy_n[w] = s.fy_n[w];
    m.last_contact.kappa[w] = s.slip_ratio[w];
    m.last_contact.alpha_rad[w] = s.slip_angle_rad[w];
  }
  return m;
}

MotionDemandOut to_demand(const ev4wd_MotionDemand& m) {
  MotionDemandOut d;
  d.fx_total_n = m.fx_total_n;
  d.mz_nm = m.mz_nm;
  d.vx_ref_m_s = m.vx_ref_m_s;
  d.yaw_rate_ref_rad_s = m.yaw_rate_ref_rad_s;
  d.steer_rad = m.steer_rad;
  return d;
}

ev4wd_MotionDemand to_idl(const MotionDemandOut& d, std::uint64_t step, bool finished) {
  ev4wd_MotionDemand m{};
  m.step = step;
  m.fx_total_n = d.fx_total_n;
  m.mz_nm = d.mz_nm;
  m.vx_ref_m_s = d.vx_ref_m_s;
  m.yaw_rate_ref_rad_s = d.yaw_rate_ref_rad_s;
  m.steer_rad = d.steer_rad;
  m.finished = finished;
  return m;
}

stage::WheelReport to_report(const ev4wd_WheelState& s) {
  return stage::WheelReport{s.i_d_a, s.i_q_a, s.torque_nm};
}

VehicleSample to_sample(const ev4wd_VehicleState& v) {
  VehicleSample x;
  x.step = v.step;
  x.x_m = v.x_m;
  x.y_m = v.y_m;
  x.yaw_rad = v.yaw_rad;
  x.vx_m_s = v.vx_m_s;
  x.vy_m_s = v.vy_m_s;
  x.yaw_rate_rad_s = v.yaw_rate_rad_s;
  for (std::size_t w = 0; w < kWheels; ++w) {
    x.omega_rad_s[w] = v.omega_rad_s[w];
  }
  return x;
}

DemandSample to_sample(const ev4wd_MotionDemand& d) {
  return DemandSample{d.step, d.vx_ref_m_s, d.yaw_rate_ref_rad_s, d.steer_rad, d.fx_total_n, d.mz_nm};
}

AllocatorSample to_sample(const ev4wd_AllocatorStatus& a) {
  AllocatorSample x;
  x.step = a.step;
  x.fx_unallocated_n = a.fx_unallocated_n;
  x.mz_unallocated_nm = a.mz_unallocated_nm;
  x.status = a.status;
  x.wheels_alive_mask = a.wheels_alive_mask;
  x.solve_time_us = a.solve_time_us;
  x.iterations = static_cast<int>(a.iterations);
  x.solved = a.solved || a.solve_time_us > 0.0;  // as Simulation::step
  for (std::size_t w = 0; w < kWheels; ++w) {
    x.torque_planned_nm[w] = a.torque_planned_nm[w];
  }
  return x;
}

PlantSample to_sample(const ev4wd_PlantStep& p) {
  PlantSample x;
  x.step = p.step;
  for (std::size_t w = 0; w < kWheels; ++w) {
    x.fz_n[w] = p.fz_n[w];
    x.fx_n[w] = p.fx_n[w];
    x.fy_n[w] = p.fy_n[w];
    x.slip_ratio[w] = p.slip_ratio[w];
    x.slip_angle_rad[w] = p.slip_angle_rad[w];
  }
  x.e_drive_j = p.e_drive_j;
  x.e_slip_long_j = p.e_slip_long_j;
  x.e_slip_lat_j = p.e_slip_lat_j;
  x.e_drag_j = p.e_drag_j;
  x.e_rolling_j = p.e_rolling_j;
  x.kinetic_after_j = p.kinetic_after_j;
  x.kinetic_start_j = p.kinetic_start_j;
  return x;
}

WheelSample to_sample(const ev4wd_WheelState& s, std::uint64_t writer) {
  WheelSample x;
  x.step = s.step;
  x.wheel = s.wheel;
  x.writer = writer;
  x.torque_nm = s.torque_nm;
  x.i_d_a = s.i_d_a;
  x.i_q_a = s.i_q_a;
  x.u_d_v = s.u_d_v;
  x.u_q_v = s.u_q_v;
  x.health = s.health;
  x.e_in_j = s.e_in_j;
  x.e_copper_j = s.e_copper_j;
  x.e_series_j = s.e_series_j;
  x.e_iron_j = s.e_iron_j;
  x.e_mech_j = s.e_mech_j;
  x.e_magnetic_change_j = s.e_magnetic_change_j;
  x.e_inverter_j = s.e_inverter_j;
  return x;
}

}  // namespace ev4wd::svc
