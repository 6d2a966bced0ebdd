# The speed schedule (docs/theory.md section 12) at a top speed of 0.5 and 1 m/s, the robot's limits as each
# scenario has them (omega_max 1 rad/s, accel 0.5 m/s^2), on the paper's eight scenarios and the shipped building
# maps, 10 seeds, no faults. Run and report with:
#
#   contourfollow sweep campaigns/speed.yaml --out docs/speed --report SPEED.md
#
# The report lists, per variant, the runs that fail their scenario's acceptance, the settled error and the
# speed figures (mean speed, share of time at the top speed).
name: speed
description: the paper's scenarios and the shipped maps at the paper's speed, 0.5 m/s and 1 m/s
scenarios: [straight-wall, smooth-wall, near-circle, box, office, door-trap, corridor-obstacles, blocked-corridor,
            willow, aces]
seeds: 10
variants:
  default: {}
  top-0.5: {speed_mps: 0.5}
  top-1.0: {speed_mps: 1.0}
