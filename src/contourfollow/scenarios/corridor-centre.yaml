name: corridor-centre
description: "Corridor centre: hold the middle of a 2 m corridor past doors on both sides and a side corridor"
# The paper's introduction: "navigation along corridors by setting a desired distance relative to the centre of
# the corridor". Doors open into rooms on both sides, a side corridor leaves on the left; the robot keeps the
# middle from both walls' estimates and follows one wall where the other opens. d_des_m is only the distance
# held before both walls have been measured.
world:
  obstacles:
    # the corridor: y = 0 (the right wall, driving +x) and y = 2 (the left wall), with a door 0.9 m wide into a
    # room at x = 6 and x = 23 on the right, at x = 12 on the left, and a side corridor 1.6 m wide at x = 18
    - {type: segment, points: [[-1.0, 0.0], [6.0, 0.0]]}
    - {type: segment, points: [[6.9, 0.0], [23.0, 0.0]]}
    - {type: segment, points: [[23.9, 0.0], [34.0, 0.0]]}
    - {type: polyline, points: [[5.0, 0.0], [5.0, -3.0], [9.0, -3.0], [9.0, 0.0]]}
    - {type: polyline, points: [[22.0, 0.0], [22.0, -2.5], [25.0, -2.5], [25.0, 0.0]]}
    - {type: segment, points: [[-1.0, 2.0], [12.0, 2.0]]}
    - {type: segment, points: [[12.9, 2.0], [18.0, 2.0]]}
    - {type: segment, points: [[19.6, 2.0], [34.0, 2.0]]}
    - {type: polyline, points: [[11.0, 2.0], [11.0, 5.0], [14.0, 5.0], [14.0, 2.0]]}
    - {type: polyline, points: [[18.0, 2.0], [18.0, 9.0], [19.6, 9.0], [19.6, 2.0]]}
    - {type: segment, points: [[-1.0, 0.0], [-1.0, 2.0]]}
start: [0.0, 0.8, 0.0]
duration_s: 100
controller: {preset: default, d_des_m: 0.8, v_mps: 0.3, side: centre}
acceptance: {settled_p95_max_m: 0.03, reach: [28.0, 1.0, 0.5]}
