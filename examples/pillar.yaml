# A custom scenario: a 6 x 4 m room with a round pillar, the robot following the pillar on its right.
# Run it with:  contourfollow run examples/pillar.yaml --seed 0
name: pillar
description: "go round a 0.5 m pillar at 0.4 m and 0.2 m/s in a 6 x 4 m room"
world:
  obstacles:
    - {type: rectangle, center: [0.0, 0.0], size: [6.0, 4.0]}        # the room's walls (not solid: we are inside)
    - {type: circle, center: [0.0, 0.0], radius: 0.5, solid: true}   # the pillar
start: [-0.9, 0.0, 90.0]     # x m, y m, heading deg: 0.4 m from the pillar's face, heading along it
duration_s: 60
lap_centre: [0.0, 0.0]       # laps are counted round this point
controller: {preset: default, d_des_m: 0.4, v_mps: 0.2, side: right}
acceptance: {settled_p95_max_m: 0.05, min_laps: 1.0}
