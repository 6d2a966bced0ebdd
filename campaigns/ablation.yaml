# What each engineering rule of the controller is for: every rule switched off in turn (FollowerParams.rules), and
# the project's corrections of the paper's filter and distance estimate, on the paper's eight scenarios and the
# shipped building maps, 10 seeds each, no faults. The table of docs/theory.md ("Ablation") comes from:
#
#   contourfollow sweep campaigns/ablation.yaml --out docs/ablation --report docs/ablation/ABLATION.md
#
# Each variant changes one thing against `default`; the report lists for each the runs failing their acceptance
# and the settled error.
name: ablation
description: each engineering rule switched off in turn, paper scenarios and shipped maps, no faults
scenarios: [straight-wall, smooth-wall, near-circle, box, office, door-trap, corridor-obstacles, blocked-corridor,
            willow, aces]
seeds: 10
variants:
  default: {}
  no-inside-footprint: {params: {rules: {inside_footprint: false}}}
  no-lone-returns: {params: {rules: {lone_returns: false}}}
  no-guard-persistence: {params: {rules: {guard_persistence: false}}}
  no-loss-persistence: {params: {rules: {loss_persistence: false}}}
  no-blind-hold: {params: {rules: {blind_hold: false}}}
  no-fill-perpendicular: {params: {rules: {fill_perpendicular: false}}}
  no-protective-stop: {params: {rules: {protective_stop: false}}}
  no-speed-schedule: {params: {rules: {speed_schedule: false}}}
  no-close-gaps: {params: {rules: {close_gaps: false}}}
  no-jump-loss: {params: {rules: {jump_loss: false}}}
  no-drift-loss: {params: {rules: {drift_loss: false}}}
  no-nearer-loss: {params: {rules: {nearer_loss: false}}}
  no-grown-exit: {params: {rules: {grown_exit: false}}}
  no-plain-zone: {params: {rules: {plain_zone: false}}}
  no-sustained-turn: {params: {rules: {sustained_turn: false}}}
  no-small-orbit: {params: {rules: {small_orbit: false}}}
  no-stuck-switch: {params: {rules: {stuck_switch: false}}}
  no-speed-governor: {params: {rules: {speed_governor: false}}}
  no-contour-circle: {params: {rules: {contour_circle: false}}}
  no-watchdog: {params: {rules: {watchdog: false}}}
  no-curvature-correction: {params: {curvature_correction: false}}
  no-rate-prediction: {params: {kalman: {predict_rate: false}}}
  paper-distance: {params: {distance_estimator: eq12}}
  paper-filter: {params: {kalman: {q_rad2: 0.0, predict_rate: false}}}
  single-point-guard: {params: {guard: {min_points: 1}}}
