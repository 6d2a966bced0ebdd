name: sri-kwing
description: "SRI AI Center K-wing (Stage bitmap, 0.1 m cells): follow the interior contour 600 s at 0.3 m/s, 0.4 m"
# The map is GPL-2.0 and is NOT shipped with contourfollow: it is read from the shared data folder
# ($CONTOURFOLLOW_SHARED_DIR, by default ../shared beside the project checkout). Settings as in MAP_DEFAULTS.
map: ${CONTOURFOLLOW_SHARED_DIR}/data/maps/sri-kwing/SRI-AIC-kwing.yaml
start: auto
duration_s: 600
seeds: 5
controller: {preset: default, d_des_m: 0.4, v_mps: 0.3}
acceptance: {settled_p95_max_m: 0.05, settled_p95_cells: 1, min_settled_fraction: 0.025, min_path_fraction: 0.6, max_idle_s: 60}
