# ISO 3888-1 double lane change course at 80 km/h on a high-adhesion road, as a maneuver file.
# Equal to the built-in `dlc-80-high-mu` (a test checks it); copy it to make your own variants.
# Course (reference parameters.md): sections 15 / 30 / 25 / 25 / 15 m, third lane offset 3.5 m; the driver
# follows the centre line, entered after 2 s at 80 km/h (44.444 m), reference speed held.
name: dlc-80-high-mu
description: ISO 3888-1 double lane change course (3.5 m) at 80 km/h, mu 0.85
vehicle: vehicle-b
duration_s: 9.0
mu: 0.85
speed:
  time_s: [0.0]
  speed_kmh: [80.0]
path:
  preview_time_s: 0.5
  transitions:
    - {x_start_m: 59.444444444444444, length_m: 30.0, to_offset_m: 3.5}   # section 2
    - {x_start_m: 114.44444444444444, length_m: 25.0, to_offset_m: 0.0}   # section 4
upper_controller: lqr-dyc
