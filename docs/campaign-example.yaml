# visiwalk campaign docs/campaign-example.yaml -o campaign
# Section V's question as a campaign: does lateral motion near the locus change the walk
# under localisation noise? 2 x 10 walks on the paper scene, paired by seed.
name: lateral-under-noise
maps: [garcia2013]          # shipped example names or map files (relative to this file)
queries: [paper]            # omit: every reachable query of each map
noise:
  - {model: tick, xy: 0.2, yaw_deg: 10}
seeds: 10                   # seeds 0..9 (or a list)
settings:                   # swept: every combination of these lists
  lateral: [false, true]
fixed:                      # every run
  speed: 0.2
walks: false                # true: also DIR/walks/<task>.json per run
