# The real-map acceptance over many auto starts: 600 s at 0.3 m/s and 0.4 m on the shipped building
# maps, no faults. To check a map of your own, add its map_server YAML to the list (any path; every run picks its
# start from its seed with `--start auto`) and run:
#
#   contourfollow sweep campaigns/maps.yaml --out docs/maps --report MAPS.md
#
# The report lists every broken run with its seed and what broke (collision, accuracy, progress); replay one with
# `contourfollow run MAP.yaml --seed N --start auto` to see it.
name: maps
description: real-map acceptance over auto starts, no faults
scenarios: [willow, aces]
seeds: 20
baseline: true
