# Every fault on every paper scenario (`contourfollow list`), 20 seeds, at each fault's default level and on a
# ladder of levels to find where each fault starts to break a run. Run and report with:
#
#   contourfollow sweep campaigns/robustness.yaml --out docs/robustness --report ROBUSTNESS.md
#
# (7,680 runs, a few minutes on two cores; add --seeds N, --ladder-seeds M for a smaller campaign: the report
# says so). Levels are the fault's level field (sim/faults.py). The results go to docs/robustness/results.sqlite
# (not committed): adding --resume to the command rebuilds the report from them at once.
name: robustness
description: every fault on every paper scenario, default levels and ladders
scenarios: [straight-wall, smooth-wall, near-circle, box, office, door-trap, corridor-obstacles, blocked-corridor]  # the paper's eight
seeds: 20
baseline: true
faults:
  noise: {default: 0.01, ladder: [0.02, 0.05, 0.1]}           # range noise sigma, m
  dropout: {default: 0.1, ladder: [0.2, 0.3, 0.5]}            # share of beams with no return (inf or NaN)
  spikes: {default: 0.05, ladder: [0.005, 0.01, 0.02, 0.1]}   # share of beams with a false short echo
  mixed_pixels: {default: 0.5, ladder: [0.25, 1.0]}           # share of range edges with a mixed pixel
  frozen: {default: 1.0, ladder: [2.0, 5.0]}                  # s frozen (same stamp) every 20 s
  blackout: {default: 1.0, ladder: [2.0, 5.0]}                # s without any return every 20 s
  latency: {default: 0.1, ladder: [0.2, 0.3]}                 # s between the scan and the control step
  odom_scale: {default: 0.05, ladder: [0.1, 0.2, 0.4]}        # odometry scale error (v and omega)
  slip: {default: 0.05, ladder: [0.1, 0.2, 0.5]}              # share of steps the wheels slip (half the motion)
  lag: {default: 0.2, ladder: [0.5, 1.0]}                     # actuator time constant, s
  rate_limit: {default: 0.5, ladder: [0.25, 0.1]}             # acceleration limits scaled by
  glass: {default: 0.1, ladder: [0.02, 0.05, 0.2]}            # share of 1 m wall panes made of glass
  moving_obstacle: {default: 0.2, ladder: [0.1, 0.4, 0.8]}    # speed of a 0.2 m disc crossing 2.5 m ahead, m/s
