# Navigation on the building maps: 40 seeded start/goal pairs per map (`--goal auto`: a goal at least 10 m of path
# away, drawn from the seed), 0.3 m/s; the tangent leave rule and Bug2, the tangent rule with range noise and an
# odometry scale error, and Bug2 with the state-machine baseline as its wall follower on the same pairs.
# NAVIGATION.md comes from:
#
#   contourfollow sweep campaigns/navigation.yaml --out contourfollow-out/navigation --report NAVIGATION.md
#
# (add --seeds N for a smaller campaign: the report says so).
name: navigation
task: navigate
description: go to a goal on the building maps with the paper's controller as the obstacle avoider
scenarios: [willow, aces, sri-kwing]
seeds: 40
goal: auto
speed_mps: 0.3
variants:
  tangent: {strategy: tangent}
  tangent-faults: {strategy: tangent, faults: [noise=0.01, odom_scale=0.02]}
  bug2: {strategy: bug2}
  bug2-state-machine: {strategy: bug2, follower: state-machine}
