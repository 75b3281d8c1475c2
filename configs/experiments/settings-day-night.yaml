# Paper 001's day/night protocol in every shipped setting, on the settings-day-night dataset: random
# pairs within each database and across day (daylight, ceiling lights off) and each setting's own
# night (lab, office: the ceiling lights; the other settings: one dim night source). The report has
# a table per database and per day/night pair; settings-day-lights pairs day with the ceiling lights
# instead. Compare lighting modes with `--dataset BAKED --dataset CLASSIC`.
name: settings-day-night
protocol: pose
description: "Relative-pose errors across day and night in every setting (paper 001 protocol)"
seed: 0
format: auto
methods:
  - name: minwarping
    method: minwarping
    description: "MinWarping: NSAD on edge-filtered images saturated as Table B.19's integer pixel scale does (127 / 2310.72), full 96x96 search"
    params: {edge_clip: 0.0549612}  # vpr.holistic.preprocessing.FLEER_EDGE_CLIP
  - name: compass
    method: compass
    description: "Visual Compass, 7 scale planes, edge filter (orientation only)"
    params: {}
pose:
  same_pairs: 500           # per database (paper: 10000; 96 images per database here)
  cross_pairs: 1000         # per day/night database pair (paper: 10000)
  day: day
  night: night
  bin_width: 0.1
  min_bin_count: 30
  min_bearing_distance: 0.05
  runtime_pairs: 20
