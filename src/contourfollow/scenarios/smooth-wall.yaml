name: smooth-wall
description: "Fig. 7: follow a wall whose direction changes smoothly (sine, 0.5 m amplitude, 8 m wavelength)"
world:
  obstacles:
    - {type: wave, start: [-2.0, 0.0], length: 40.0, amplitude: 0.5, wavelength: 8.0, step: 0.05}
start: [0.0, 0.9, 0.0]
duration_s: 150
controller: {preset: default, d_des_m: 0.5, v_mps: 0.2, side: right}
acceptance: {settled_p95_max_m: 0.02, reach: [26.0, 0.5, 1.0]}
