#include "params/presets.hpp"

#include <cstdint>
#include <stdexcept>

#include <fmt/format.h>

namespace ev4wd {

VehicleParams vehicle_a() {
  VehicleParams p;  // the defaults of VehicleParams are vehicle A (reference parameters.md)
  p.name = "vehicle-a";
  DriveParams front;
  front.motor = MotorParams{};  // motor set A
  front.inverter = InverterParams{300.0, 0.0};
  DriveParams rear = front;
  rear.inverter.series_r_ohm = 0.12;  // seed 000: series power resistors on the rear motors
  p.drives = {front, front, rear, rear};
  return p;
}

InverterLossParams automotive_igbt_module_losses() {
  // deploy/params/vehicle-a-inv.yaml gives the sources of these numbers.
  InverterLossParams l;
  l.hot = {0.80, 2.0e-3, 0.85, 1.6e-3};
  l.cold = {0.90, 1.4e-3, 1.05, 1.25e-3};
  l.has_cold = true;
  l.junction_temperature_c = 150.0;
  // tools/results/inverter_switching.py: the fit to deploy/params/igbt-650v-400a-switching.csv over 10-80 A.
  l.igbt = {4.99725e-4, 3.74962e-5, 3.1158e-9};
  l.diode = {5.98254e-4, 3.07066e-5, -3.83832e-8};
  l.ref_voltage_v = 300.0;
  l.voltage_exponent = 1.0;
  l.rated_current_a = 400.0;
  l.f_sw_hz = 10000.0;
  return l;
}

VehicleParams vehicle_a_inv() {
  VehicleParams p = vehicle_a();
  p.name = "vehicle-a-inv";
  for (DriveParams& d : p.drives) {
    d.inverter.losses = automotive_igbt_module_losses();
  }
  return p;
}

VehicleParams vehicle_b() {
  VehicleParams p;
  p.name = "vehicle-b";
  p.mass_kg = 1412.0;  // seed 001 Table III
  p.iz_kg_m2 = 1536.7;
  p.lf_m = 1.015;
  p.lr_m = 1.895;
  p.track_m = 1.675;
  p.wheel_radius_m = 0.308;
  p.wheel_inertia_kg_m2 = 2.5;
  p.cg_height_m = 0.55;  // chosen (not in the paper)
  DriveParams d;
  d.motor.pole_pairs = 10;  // motor set B (constructed, parameters.md)
  d.motor.psi_f_wb = 0.15;
  d.motor.rs_ohm = 0.05;
  d.motor.ld_h = 0.5e-3;
  d.motor.lq_h = 0.5e-3;
  d.motor.ke_s = 0.004;
  d.motor.kh_s_rad_s = 4.0;
  d.motor.i_max_a = 240.0;
  d.motor.power_max_w = 30000.0;
  d.inverter = InverterParams{400.0, 0.0};
  p.drives = {d, d, d, d};
  return p;
}

VehicleParams vehicle_preset(std::string_view name) {
  if (name == "vehicle-a") {
    return vehicle_a();
  }
  if (name == "vehicle-b") {
    return vehicle_b();
  }
  if (name == "vehicle-a-inv") {
    return vehicle_a_inv();
  }
  throw std::invalid_argument("unknown vehicle preset '" + std::string(name) +
                              "' (known: vehicle-a, vehicle-b, vehicle-a-inv)");
}

std::string params_canonical_text(const VehicleParams& p) {
  std::string s;
  auto add = [&s](std::string_view key, double v) { s += fmt::format("{} = {:.17g}\n", key, v); };
  add("mass_kg", p.mass_kg);
  add("iz_kg_m2", p.iz_kg_m2);
  add("lf_m", p.lf_m);
  add("lr_m", p.lr_m);
  add("track_m", p.track_m);
  add("cg_height_m", p.cg_height_m);
  add("wheel_radius_m", p.wheel_radius_m);
  add("wheel_inertia_kg_m2", p.wheel_inertia_kg_m2);
  add("drag_coefficient", p.drag_coefficient);
  add("frontal_area_m2", p.frontal_area_m2);
  add("air_density_kg_m3", p.air_density_kg_m3);
  add("rolling_coefficient", p.rolling_coefficient);
  add("steering_ratio", p.steering_ratio);
  add("load_transfer_time_constant_s", p.load_transfer_time_constant_s);
  add("low_speed_slip_floor_m_s", p.low_speed_slip_floor_m_s);
  const TireParams& t = p.tire;
  for (const auto& [k, v] : {std::pair<const char*, double>{"p_cx1", t.p_cx1},
                             {"p_dx1", t.p_dx1},
                             {"p_ex1", t.p_ex1},
                             {"p_kx1", t.p_kx1},
                             {"p_hx1", t.p_hx1},
                             {"p_vx1", t.p_vx1},
                             {"r_bx1", t.r_bx1},
                             {"r_bx2", t.r_bx2},
                             {"r_cx1", t.r_cx1},
                             {"r_ex1", t.r_ex1},
                             {"r_hx1", t.r_hx1},
                             {"p_cy1", t.p_cy1},
                             {"p_dy1", t.p_dy1},
                             {"p_ey1", t.p_ey1},
                             {"p_ky1", t.p_ky1},
                             {"r_by1", t.r_by1},
                             {"r_by2", t.r_by2},
                             {"r_by3", t.r_by3},
                             {"r_cy1", t.r_cy1},
                             {"r_ey1", t.r_ey1},
                             {"r_hy1", t.r_hy1},
                             {"r_vy1", t.r_vy1},
                             {"r_vy4", t.r_vy4},
                             {"r_vy5", t.r_vy5},
                             {"r_vy6", t.r_vy6}}) {
    add(std::string("tire.") + k, v);
  }
  for (std::size_t w = 0; w < kWheels; ++w) {
    const DriveParams& d = p.drives[w];
    const std::string pre = std::string("drive.") + std::string(kWheelNames[w]) + ".";
    add(pre + "pole_pairs", d.motor.pole_pairs);
    add(pre + "psi_f_wb", d.motor.psi_f_wb);
    add(pre + "rs_ohm", d.motor.rs_ohm);
    add(pre + "ld_h", d.motor.ld_h);
    add(pre + "lq_h", d.motor.lq_h);
    add(pre + "ke_s", d.motor.ke_s);
    add(pre + "kh_s_rad_s", d.motor.kh_s_rad_s);
    add(pre + "iron_omega_e_floor_rad_s", d.motor.iron_omega_e_floor_rad_s);
    add(pre + "i_max_a", d.motor.i_max_a);
    add(pre + "power_max_w", d.motor.power_max_w);
    add(pre + "vdc_v", d.inverter.vdc_v);
    add(pre + "series_r_ohm", d.inverter.series_r_ohm);
    // Only when the power stage has losses, so that the fingerprints of the lossless sets stay what they were.
    const InverterLossParams& l = d.inverter.losses;
    if (!l.lossless()) {
      add(pre + "inv_v_ce0_v", l.hot.v_ce0_v);
      add(pre + "inv_r_ce_ohm", l.hot.r_ce_ohm);
      add(pre + "inv_v_f0_v", l.hot.v_f0_v);
      add(pre + "inv_r_f_ohm", l.hot.r_f_ohm);
      if (l.has_cold) {
        add(pre + "inv_v_ce0_25c_v", l.cold.v_ce0_v);
        add(pre + "inv_r_ce_25c_ohm", l.cold.r_ce_ohm);
        add(pre + "inv_v_f0_25c_v", l.cold.v_f0_v);
        add(pre + "inv_r_f_25c_ohm", l.cold.r_f_ohm);
      }
      add(pre + "inv_junction_temperature_c", l.junction_temperature_c);
      add(pre + "inv_e_ts_a_j", l.igbt.a_j);
      add(pre + "inv_e_ts_b_j_per_a", l.igbt.b_j_per_a);
      add(pre + "inv_e_ts_c_j_per_a2", l.igbt.c_j_per_a2);
      add(pre + "inv_e_rec_a_j", l.diode.a_j);
      add(pre + "inv_e_rec_b_j_per_a", l.diode.b_j_per_a);
      add(pre + "inv_e_rec_c_j_per_a2", l.diode.c_j_per_a2);
      add(pre + "inv_rated_current_a", l.rated_current_a);
      add(pre + "inv_ref_voltage_v", l.ref_voltage_v);
      add(pre + "inv_voltage_exponent", l.voltage_exponent);
      add(pre + "inv_f_sw_hz", l.f_sw_hz);
    }
  }
  return s;
}

std::string params_fingerprint(const VehicleParams& p) {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a 64
  for (const char c : params_canonical_text(p)) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return fmt::format("fnv1a64:{:016x}", h);
}

}  // namespace ev4wd
