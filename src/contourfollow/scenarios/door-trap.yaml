name: door-trap
description: "Fig. 17: a corridor with an open door that forms a U-shaped trap with a wall stub; get through it"
world:
  obstacles:
    - {type: segment, points: [[-1.0, 0.0], [15.0, 0.0]]}
    - {type: segment, points: [[-1.0, 2.0], [15.0, 2.0]]}
    # a wall stub and the open door leaf, 1.4 m apart: the U
    - {type: rectangle, center: [4.55, 0.4], size: [0.1, 0.8], solid: true}
    - {type: rectangle, center: [6.025, 0.425], size: [0.05, 0.85], solid: true}
start: [1.0, 0.38, 0.0]
duration_s: 220
controller: {preset: default, d_des_m: 0.38, v_mps: 0.15, side: right}
acceptance: {settled_p95_max_m: 0.05, reach: [12.0, 0.38, 0.5]}
