#include "sim/sim_config.hpp"

#include <stdexcept>

#include "control/drive_limits.hpp"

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

void add_strategy_option(std::map<std::string, double>& options, const std::string& key_value) {
  const auto eq = key_value.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument("--option '" + key_value + "': expected KEY=VALUE");
  }
  const std::string value = key_value.substr(eq + 1);
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != value.size()) {
    throw std::invalid_argument("--option '" + key_value + "': value is not a number");
  }
  options[key_value.substr(0, eq)] = v;
}

}  // namespace ev4wd
