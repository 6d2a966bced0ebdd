name: closed-room
description: "A hall (16 x 10 m) with a closed room (4 x 3 m, no door) and two boxes: navigate to a goal, or into the room (unreachable)"
# The navigation scenario: `contourfollow navigate closed-room --goal 12,5` is reachable round the boxes;
# `--goal 8,5` lies inside the closed room and must be declared unreachable.
world:
  obstacles:
    - type: polygon
      points: [[0.0, 0.0], [16.0, 0.0], [16.0, 10.0], [0.0, 10.0]]
    - {type: rectangle, center: [8.0, 5.0], size: [4.0, 3.0]}
    - {type: rectangle, center: [3.5, 7.5], size: [1.0, 1.0], solid: true}
    - {type: rectangle, center: [12.5, 2.0], size: [1.5, 1.0], solid: true}
start: [1.5, 5.0, 0.0]
duration_s: 300
controller: {preset: default, d_des_m: 0.4, v_mps: 0.3}
acceptance: {settled_p95_max_m: 0.05}
