# Vehicle A-inv: vehicle A (vehicle-a.yaml, every chassis and motor number the same) whose four inverters have the
# conduction and switching losses of an automotive IGBT six-pack (common/model/inverter_loss.hpp: the closed forms
# of Infineon AN2008-03, "IGBT Power Losses Calculation Using the Data-Sheet Parameters", under SVPWM, with switching
# energies as curves in current).
# Every number carries its source. "chosen" = not in the paper, a documented engineering choice.
#
# Power stage: Infineon HybridPACK 1 FS400R07A1E3 (final data sheet V3.4, 2018-08-09), an automotive-qualified
# six-pack of Trench/Fieldstop IGBT3 with Emitter Controlled 3 diodes, VCES = 650 V, IC nom = 400 A, for EV drives
# "up to 20-30 kW" and DC links up to 420 V: the class of vehicle A's 300 V, 100 N m drives. From the data sheet:
# VCE,sat = 1.45 V typical at 400 A, Tvj = 25 C. The linearisation at the operating temperature (Tvj = 150 C) and
# the switching energies are chosen values typical of this 650 V IGBT3 class (VCE,sat about 1.6 V and VF about
# 1.5 V at 400 A, 150 C; Eon + Eoff about 16 mJ and Erec about 6.5 mJ at 300 V, 400 A), not read off the data
# sheet's curves. The switching energies are curves in current (E_rec in particular is far from linear at the
# drive's 10-70 A), fitted to the datasheet-class points of deploy/params/igbt-650v-400a-switching.csv.
# Modulation: SVPWM (the drives' voltage circle V_dc / sqrt 3).
name: vehicle-a-inv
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
      vdc_v: 300
      series_r_ohm: 0           # voltage circle radius 173 V (vdc_v)
      v_ce0_v: 0.80             # IGBT threshold of the linearised output characteristic, Tvj 150 C (chosen, class)
      r_ce_ohm: 0.0020          # IGBT slope: 0.80 V + 400 A * 2.0 mOhm = 1.60 V at IC nom, 150 C (chosen, class)
      v_f0_v: 0.85              # diode threshold, Tvj 150 C (chosen, class)
      r_f_ohm: 0.0016           # diode slope: 0.85 V + 400 A * 1.6 mOhm = 1.49 V at IF nom, 150 C (chosen, class)
      v_ce0_25c_v: 0.90         # the same at Tvj 25 C: 0.90 V + 400 A * 1.4 mOhm = 1.46 V, the data sheet's
      r_ce_25c_ohm: 0.0014      #   VCE,sat = 1.45 V typical at 400 A, 25 C (threshold falls, slope rises with Tvj)
      v_f0_25c_v: 1.05          # diode at 25 C: 1.05 V + 400 A * 1.25 mOhm = 1.55 V (chosen, class: VF falls
      r_f_25c_ohm: 0.00125      #   with temperature at IF nom for emitter-controlled diodes)
      junction_temperature_c: 150   # chosen: the operating temperature of the losses (no thermal model)
      # Switching energies per pulse at 300 V, 150 C: E(I) = a + b I + c I^2, the fit by
      # tools/results/inverter_switching.py to deploy/params/igbt-650v-400a-switching.csv (datasheet-class points)
      # over 10-80 A, the drive's range; E_rec held non-decreasing up to rated_current_a. docs/physics.md shows it.
      e_ts_a_j: 4.99725e-4      # IGBT E_on + E_off: offset ...
      e_ts_b_j_per_a: 3.74962e-5    # ... slope ...
      e_ts_c_j_per_a2: 3.1158e-9    # ... curvature
      e_rec_a_j: 5.98254e-4     # diode E_rec: offset ...
      e_rec_b_j_per_a: 3.07066e-5   # ... slope ...
      e_rec_c_j_per_a2: -3.83832e-8 # ... curvature (concave: E_rec flattens at high current)
      rated_current_a: 400      # IC nom: the curve is >= 0 and rising up to here
      ref_voltage_v: 300        # the energies' test voltage: VCC = 300 V (data sheet test conditions)
      voltage_exponent: 1.0     # chosen: energies linear in V_dc (AN2008-03)
      f_sw_hz: 10000            # chosen: 10 kHz PWM, usual for traction inverters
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
      v_ce0_v: 0.80             # IGBT threshold of the linearised output characteristic, Tvj 150 C (chosen, class)
      r_ce_ohm: 0.0020          # IGBT slope: 0.80 V + 400 A * 2.0 mOhm = 1.60 V at IC nom, 150 C (chosen, class)
      v_f0_v: 0.85              # diode threshold, Tvj 150 C (chosen, class)
      r_f_ohm: 0.0016           # diode slope: 0.85 V + 400 A * 1.6 mOhm = 1.49 V at IF nom, 150 C (chosen, class)
      v_ce0_25c_v: 0.90         # the same at Tvj 25 C: 0.90 V + 400 A * 1.4 mOhm = 1.46 V, the data sheet's
      r_ce_25c_ohm: 0.0014      #   VCE,sat = 1.45 V typical at 400 A, 25 C (threshold falls, slope rises with Tvj)
      v_f0_25c_v: 1.05          # diode at 25 C: 1.05 V + 400 A * 1.25 mOhm = 1.55 V (chosen, class: VF falls
      r_f_25c_ohm: 0.00125      #   with temperature at IF nom for emitter-controlled diodes)
      junction_temperature_c: 150   # chosen: the operating temperature of the losses (no thermal model)
      # Switching energies per pulse at 300 V, 150 C: E(I) = a + b I + c I^2, the fit by
      # tools/results/inverter_switching.py to deploy/params/igbt-650v-400a-switching.csv (datasheet-class points)
      # over 10-80 A, the drive's range; E_rec held non-decreasing up to rated_current_a. docs/physics.md shows it.
      e_ts_a_j: 4.99725e-4      # IGBT E_on + E_off: offset ...
      e_ts_b_j_per_a: 3.74962e-5    # ... slope ...
      e_ts_c_j_per_a2: 3.1158e-9    # ... curvature
      e_rec_a_j: 5.98254e-4     # diode E_rec: offset ...
      e_rec_b_j_per_a: 3.07066e-5   # ... slope ...
      e_rec_c_j_per_a2: -3.83832e-8 # ... curvature (concave: E_rec flattens at high current)
      rated_current_a: 400      # IC nom: the curve is >= 0 and rising up to here
      ref_voltage_v: 300        # the energies' test voltage: VCC = 300 V (data sheet test conditions)
      voltage_exponent: 1.0     # chosen: energies linear in V_dc (AN2008-03)
      f_sw_hz: 10000            # chosen: 10 kHz PWM, usual for traction inverters
