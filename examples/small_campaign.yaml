# A small campaign: the straight wall, without faults and with range dropouts, for two controller variants.
# From the command line:
#   contourfollow sweep examples/small_campaign.yaml --out contourfollow-out/small --max-duration 30 --report SMALL.md
name: small
description: straight wall, dropouts at 0 and 10 %, the default speed and a faster robot
scenarios: [straight-wall]
seeds: 2
baseline: true                       # also every run without faults
faults:
  dropout: {default: 0.1}            # 10 % of the beams without a return
variants:
  default: {}
  fast: {speed_mps: 0.4}
