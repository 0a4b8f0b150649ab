#include "sim/stages.hpp"

#include "control/drive_limits.hpp"

namespace ev4wd::stage {

VehicleMeasurement measure(const VehiclePlant& plant, const VehicleState& s, const WheelContact& last_contact) {
  VehicleMeasurement m;
  m.state = s;
  m.fz_n = plant.vertical_loads_n(s.ax_m_s2, s.ay_m_s2);
  m.last_contact = last_contact;
  return m;
}

MotionDemandOut motion(const MotionController& controller, MotionState& state, std::uint64_t k, double ts_s,
                       const VehicleState& measured, const AllocationFeedback& fb) {
  const double t = static_cast<double>(k) * ts_s;
  return controller.step(state, t, measured, ts_s, fb);
}

WheelReport wheel_report(const WheelUnitState& state) {
  return WheelReport{state.i_d_meas_a, state.i_q_meas_a, state.torque_mean_nm};
}

AllocationInput allocation_input(std::uint64_t k, double ts_s, double mu, const MotionDemandOut& demand,
                                 const VehicleMeasurement& v, const PerWheel<WheelReport>& wheels,
                                 const std::vector<WheelUnit>& units) {
  const VehicleState& s = v.state;
  AllocationInput in;
  in.step = k;
  in.t_s = static_cast<double>(k) * ts_s;
  in.fx_demand_n = demand.fx_total_n;
  in.mz_demand_nm = demand.mz_nm;
  in.vx_m_s = s.vx_m_s;
  in.vy_m_s = s.vy_m_s;
  in.yaw_rate_rad_s = s.yaw_rate_rad_s;
  in.steer_rad = demand.steer_rad;
  in.mu = mu;
  in.fz_n = v.fz_n;
  in.fy_n = v.last_contact.fy_n;
  for (std::size_t w = 0; w < kWheels; ++w) {
    WheelFeedback& f = in.wheels[w];
    f.i_d_a = wheels[w].i_d_a;
    f.i_q_a = wheels[w].i_q_a;
    f.omega_rad_s = s.omega_rad_s[w];
    f.torque_nm = wheels[w].torque_nm;
    f.limits = units[w].circuit().torque_limits(s.omega_rad_s[w]);
    f.alive = true;
  }
  return in;
}

PlantInput plant_input(double steer_rad, double mu, const PerWheel<double>& torque_nm,
                       const PerWheel<TorqueLimits>& limits) {
  PlantInput p;
  p.vehicle.steer_rad = steer_rad;
  p.vehicle.mu = mu;
  for (std::size_t w = 0; w < kWheels; ++w) {
    const TorqueCheck applied = check_wheel_torque(limits[w], torque_nm[w]);
    p.vehicle.torque_nm[w] = applied.torque_nm;
    p.clamped[w] = applied.clamped;
  }
  return p;
}

}  // namespace ev4wd::stage

namespace ev4wd {

WheelUnitState initial_wheel_state(const WheelUnit& unit, const VehiclePlant& plant, const VehicleParams& vehicle,
                                   double initial_speed_m_s, std::size_t w, const VehicleState& start) {
  WheelUnitState st{};
  if (initial_speed_m_s > 0.0) {
    const double f_res = plant.drag_force_n(initial_speed_m_s);
    const double fz = vehicle.static_load_n(w);
    const double t = vehicle.wheel_radius_m * (0.25 * f_res + vehicle.rolling_coefficient * fz);
    const CurrentReference ref = unit.foc().reference(t, start.omega_rad_s[w]);
    st.motor = PmsmState{ref.i_dt_a, ref.i_qt_a};
    st.i_d_meas_a = ref.i_d_a;
    st.i_q_meas_a = ref.i_q_a;
    st.torque_mean_nm = ref.torque_nm;
    st.foc.u_d_prev_v = ref.u_d_ff_v;
    st.foc.u_q_prev_v = ref.u_q_ff_v;
  }
  return st;
}

}  // namespace ev4wd
