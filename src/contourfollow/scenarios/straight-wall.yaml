name: straight-wall
description: "Fig. 6: follow a straight wall at 0.5 m and 0.2 m/s, starting 0.3 m too far and 10 deg off"
world:
  obstacles:
    - {type: segment, points: [[-2.0, 0.0], [40.0, 0.0]]}
start: [0.0, 0.8, -10.0]
duration_s: 150
controller: {preset: default, d_des_m: 0.5, v_mps: 0.2, side: right}
acceptance: {settled_p95_max_m: 0.02, reach: [28.0, 0.5, 0.5]}
