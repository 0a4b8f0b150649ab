# Vehicle B: seed 001's vehicle (Guo et al. 2020) with motor set B.
name: vehicle-b
chassis:
  mass_kg: 1412                 # seed 001 Table III
  iz_kg_m2: 1536.7              # seed 001 Table III
  lf_m: 1.015                   # seed 001 Table III
  lr_m: 1.895                   # seed 001 Table III
  track_m: 1.675                # seed 001 Table III
  wheel_radius_m: 0.308         # seed 001 Table III
  wheel_inertia_kg_m2: 2.5      # seed 001 Table III
  cg_height_m: 0.55             # chosen (not given)
  drag_coefficient: 0.31        # chosen, as vehicle A
  frontal_area_m2: 2.1          # chosen, as vehicle A
  air_density_kg_m3: 1.2        # standard air
  rolling_coefficient: 0.010    # chosen, as vehicle A
  steering_ratio: 16            # chosen
  load_transfer_time_constant_s: 0.01
  low_speed_slip_floor_m_s: 0.5
drives:
  front:
    motor:                      # motor set B: constructed (reference parameters.md), about 540 N m
      pole_pairs: 10
      psi_f_wb: 0.15
      rs_ohm: 0.05
      ld_h: 0.0005
      lq_h: 0.0005
      ke_s: 0.004
      kh_s_rad_s: 4.0
      iron_omega_e_floor_rad_s: 50
      i_max_a: 240              # 1.5 * 10 * 0.15 * 240 = 540 N m (seed 001: IWM torque +-540 N m)
      power_max_w: 30000        # reached above about 62 km/h
    inverter:
      vdc_v: 400
      series_r_ohm: 0
  rear:
    motor:
      pole_pairs: 10
      psi_f_wb: 0.15
      rs_ohm: 0.05
      ld_h: 0.0005
      lq_h: 0.0005
      ke_s: 0.004
      kh_s_rad_s: 4.0
      iron_omega_e_floor_rad_s: 50
      i_max_a: 240
      power_max_w: 30000
    inverter:
      vdc_v: 400
      series_r_ohm: 0
