name: aces
description: "UT Austin ACES corridors (real SLAM map, 0.05 m cells): follow the interior contour 600 s at 0.3 m/s, 0.4 m"
# The settings of `contourfollow run MAP.yaml` (scenarios.MAP_DEFAULTS); nothing here is tuned to this map.
map: aces
start: auto
duration_s: 600
seeds: 5
controller: {preset: default, d_des_m: 0.4, v_mps: 0.3}
acceptance: {settled_p95_max_m: 0.05, settled_p95_cells: 1, min_settled_fraction: 0.025, min_path_fraction: 0.6, max_idle_s: 60}
