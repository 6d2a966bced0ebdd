name: near-circle
description: "Fig. 8: go round an almost circular contour (an ellipse of 2.0 x 1.8 m semi-axes) at 0.5 m"
world:
  obstacles:
    - {type: ellipse, center: [0.0, 0.0], semi_axes: [2.0, 1.8], points: 720}
start: [0.0, 2.3, 0.0]
duration_s: 150
lap_centre: [0.0, 0.0]
controller: {preset: default, d_des_m: 0.5, v_mps: 0.2, side: right}
acceptance: {settled_p95_max_m: 0.02, min_laps: 1.5}
