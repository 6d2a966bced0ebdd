name: box
description: "Fig. 15: go round a rectangular box (2.0 x 1.2 m) at 0.38 m and 0.15 m/s"
world:
  obstacles:
    - {type: rectangle, center: [0.0, 0.0], size: [2.0, 1.2], solid: true}
start: [-0.6, 0.98, 0.0]
duration_s: 200
lap_centre: [0.0, 0.0]
controller: {preset: default, d_des_m: 0.38, v_mps: 0.15, side: right}
acceptance: {settled_p95_max_m: 0.05, min_laps: 2.0}
