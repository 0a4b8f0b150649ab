#include "sim/simulation.hpp"

#include <cmath>

#include "sim/stages.hpp"

namespace ev4wd {

Simulation::Simulation(const SimConfig& cfg)
    : cfg_(cfg),
      plant_(cfg.vehicle),
      motion_(cfg.vehicle, cfg.maneuver, cfg.motion),
      strategy_(
          make_strategy(cfg.strategy, StrategyContext{cfg.vehicle, cfg.ts_s, cfg.map_path, cfg.strategy_options})),
      ledger_(static_cast<std::size_t>(std::llround(cfg.maneuver.duration_s / cfg.ts_s)) + 1) {
  if (!cfg.record_qps_path.empty()) {
    strategy_->record_qps(cfg.record_qps_path);
  }
  for (std::size_t w = 0; w < kWheels; ++w) {
    wheels_.emplace_back(cfg.vehicle.drives[w], cfg.wheel);
  }
  steps_total_ = static_cast<std::uint64_t>(std::llround(cfg.maneuver.duration_s / cfg.ts_s));
  vehicle_state_ = plant_.rolling_state(cfg.maneuver.initial_speed_m_s);
  for (std::size_t w = 0; w < kWheels; ++w) {
    wheel_states_[w] =
        initial_wheel_state(wheels_[w], plant_, cfg.vehicle, cfg.maneuver.initial_speed_m_s, w, vehicle_state_);
  }
  ledger_.set_kinetic_start(plant_.kinetic_energy_j(vehicle_state_));
}

const StepRecord& Simulation::step() {
  const double ts = cfg_.ts_s;
  const double t = static_cast<double>(k_) * ts;
  StepRecord& r = record_;
  r = StepRecord{};
  r.step = k_;
  r.t_s = t;
  const VehicleState& s = vehicle_state_;
  r.x_m = s.x_m;
  r.y_m = s.y_m;
  r.yaw_rad = s.yaw_rad;
  r.vx_m_s = s.vx_m_s;
  r.vy_m_s = s.vy_m_s;
  r.yaw_rate_rad_s = s.yaw_rate_rad_s;

  // Motion: driver, reference model, vehicle dynamics controller.
  const MotionDemandOut d = stage::motion(motion_, motion_state_, k_, ts, s);
  r.vx_ref_m_s = d.vx_ref_m_s;
  r.yaw_rate_ref_rad_s = d.yaw_rate_ref_rad_s;
  r.steer_rad = d.steer_rad;
  r.fx_demand_n = d.fx_total_n;
  r.mz_demand_nm = d.mz_nm;

  // Allocator: what the plant measured at the start of the step and what the wheels said of themselves.
  PerWheel<stage::WheelReport> reports{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    reports[w] = stage::wheel_report(wheel_states_[w]);
  }
  alloc_in_ =
      stage::allocation_input(k_, ts, cfg_.maneuver.mu, d, stage::measure(plant_, s, last_contact_), reports, wheels_);
  r.mu = cfg_.maneuver.mu;
  const AllocationOutput a = strategy_->allocate(alloc_in_);
  r.fx_unallocated_n = a.fx_unallocated_n;
  r.mz_unallocated_nm = a.mz_unallocated_nm;
  r.alloc_status = a.status;
  r.solve_time_us = a.solve_time_us;
  // Steps that enter the solve-time statistics: flagged by the strategy, or (strategies that do not flag) any step
  // with a measured solve time.
  r.solved = a.solved || a.solve_time_us > 0.0;
  r.iterations = a.iterations;

  // Wheels: inverter proxy + motor circuit, at the speed measured at the start of the step.
  PerWheel<double> torque_nm{};
  PerWheel<TorqueLimits> limits{};
  for (std::size_t w = 0; w < kWheels; ++w) {
    const WheelStepOutput o = wheels_[w].step(wheel_states_[w], a.commands[w], s.omega_rad_s[w], ts);
    torque_nm[w] = o.motor.torque_mean_nm;
    limits[w] = o.limits;
    r.torque_planned_nm[w] = a.torque_planned_nm[w];
    r.torque_nm[w] = o.motor.torque_mean_nm;
    r.omega_rad_s[w] = s.omega_rad_s[w];
    r.i_d_a[w] = o.motor.at_end.i_d_a;
    r.i_q_a[w] = o.motor.at_end.i_q_a;
    r.u_d_v[w] = o.applied.u_d_v;
    r.u_q_v[w] = o.applied.u_q_v;
    // The drive's input power from the DC bus: the motor's terminal power plus the inverter's losses.
    const double e_dc_j = stage::dc_bus_energy_j(o);
    r.p_in_w[w] = e_dc_j / ts;
    r.wheel_health[w] = o.health;
    r.e_in_j += e_dc_j;
    r.e_inverter_j += o.motor.e_inverter_j;
    r.e_copper_j += o.motor.e_copper_j;
    r.e_series_j += o.motor.e_series_j;
    r.e_iron_j += o.motor.e_iron_j;
    r.e_motor_mech_j += o.motor.e_mech_j;
    r.e_magnetic_change_j += o.motor.e_magnetic_change_j;
  }

  // Plant: the torques held to the drives' limits, as ev4wd-plant holds them.
  const stage::PlantInput pin = stage::plant_input(d.steer_rad, cfg_.maneuver.mu, torque_nm, limits);
  for (std::size_t w = 0; w < kWheels; ++w) {
    plant_torque_clamped_[w] += pin.clamped[w] ? 1U : 0U;
  }
  const VehicleStepResult p = plant_.step(s, pin.vehicle, ts);
  for (std::size_t w = 0; w < kWheels; ++w) {
    r.fz_n[w] = p.contact.fz_n[w];
    r.fx_n[w] = p.contact.fx_n[w];
    r.fy_n[w] = p.contact.fy_n[w];
    r.kappa[w] = p.contact.kappa[w];
    r.alpha_rad[w] = p.contact.alpha_rad[w];
  }
  r.e_drive_j = p.e_drive_j;
  r.e_slip_long_j = p.e_slip_long_j;
  r.e_slip_lat_j = p.e_slip_lat_j;
  r.e_drag_j = p.e_drag_j;
  r.e_rolling_j = p.e_rolling_j;
  last_contact_ = p.contact;
  vehicle_state_ = p.next;
  r.kinetic_after_j = plant_.kinetic_energy_j(vehicle_state_);
  ledger_.add(r);
  ++k_;
  return r;
}

void Simulation::run(const std::function<void(const StepRecord&)>& observer) {
  while (!finished()) {
    const StepRecord& r = step();
    if (observer) {
      observer(r);
    }
  }
}

}  // namespace ev4wd
