#include "control/inverter.hpp"

namespace ev4wd {

bool FaultInjector::inject(const WheelFault& f) {
  if (f.kind == fault_.kind && f.fraction == fault_.fraction) {
    return false;
  }
  stuck_torque_nm_ = inner_->state().torque_mean_nm;
  fault_ = f;
  return true;
}

WheelStepOutput FaultInjector::step(const WheelCommandIn& cmd, double omega_m_rad_s, double ts_s) {
  if (fault_.kind == WheelFaultKind::kNone) {
    return inner_->step(cmd, omega_m_rad_s, ts_s);
  }
  const WheelCommandIn obeyed = apply_wheel_fault(fault_, cmd, stuck_torque_nm_, inner_->state().torque_mean_nm,
                                                  inner_->torque_limits(omega_m_rad_s));
  WheelStepOutput o = inner_->step(obeyed, omega_m_rad_s, ts_s);
  o.health |= wheel_fault_health(fault_);
  return o;
}

}  // namespace ev4wd
