# Vehicle A: seed 000's B-class hatchback (Su, Liang, Kou 2023) with motor set A.
# Every number carries its source. "chosen" = not in the paper, a documented engineering choice.
name: vehicle-a
chassis:
  mass_kg: 1110                 # seed 000 Table I
  iz_kg_m2: 1343.1              # seed 000 Table I
  lf_m: 1.04                    # seed 000 Table I (CoG to front axle)
  lr_m: 1.56                    # seed 000 Table I (CoG to rear axle)
  track_m: 1.48                 # seed 000 Table I
  wheel_radius_m: 0.298         # seed 000 Table I (tire effective radius)
  cg_height_m: 0.54             # chosen (reference parameters.md)
  wheel_inertia_kg_m2: 1.0      # chosen: wheel + in-wheel rotor, per wheel
  drag_coefficient: 0.31        # chosen, B-segment (NREL FASTSim: Zoe 0.33, Swift 0.30)
  frontal_area_m2: 2.1          # chosen, B-segment
  air_density_kg_m3: 1.2        # standard air, 20 C
  rolling_coefficient: 0.010    # chosen, B-segment (FASTSim: Zoe 0.009)
  steering_ratio: 16            # chosen (reference parameters.md, maneuver 1)
  load_transfer_time_constant_s: 0.01   # chosen: suspension lag of the quasi-static load transfer
  low_speed_slip_floor_m_s: 0.5         # chosen: slip denominators never below this (standstill)
# tire: omitted -> the PAC2002 "ADAMS handbook" set of the CommonRoad vehicle models (reference parameters.md)
drives:
  front:                        # high-efficiency pair
    motor:                      # motor set A: constructed, checked in reference parameters.md
      pole_pairs: 8
      psi_f_wb: 0.12
      rs_ohm: 0.12
      ld_h: 0.001
      lq_h: 0.001
      ke_s: 0.008               # 1/Rf = Ke + Kh / w_e (seed 000 eq. 18), w_e electrical rad/s
      kh_s_rad_s: 4.5
      iron_omega_e_floor_rad_s: 50   # chosen: Rf held below this speed (finite at standstill)
      i_max_a: 70               # 1.5 * 8 * 0.12 * 70 = 100.8 N m peak
      power_max_w: 0            # no separate power limit
    inverter:
      vdc_v: 300                # voltage circle radius 173 V
      series_r_ohm: 0
  rear:                         # low-efficiency pair: seed 000's series power resistors
    motor:
      pole_pairs: 8
      psi_f_wb: 0.12
      rs_ohm: 0.12
      ld_h: 0.001
      lq_h: 0.001
      ke_s: 0.008
      kh_s_rad_s: 4.5
      iron_omega_e_floor_rad_s: 50
      i_max_a: 70
      power_max_w: 0
    inverter:
      vdc_v: 300
      series_r_ohm: 0.12        # reference parameters.md: Rs_rear = Rs + 0.12 Ohm
