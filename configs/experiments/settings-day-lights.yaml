# Paper 001's day/night protocol in every shipped setting, on the settings-day-night dataset, with
# paper 001's kind of night: day (daylight, ceiling lights off) against the ceiling lights with no
# daylight (lab, office: their night; the other settings: closed shutters). The report has a table
# per database and per day/lights pair; settings-day-night pairs day with each setting's own night.
# Compare lighting modes with `--dataset BAKED --dataset CLASSIC`.
name: settings-day-lights
protocol: pose
description: "Relative-pose errors across daylight and ceiling lights in every setting (paper 001 protocol)"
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
  night: lights
  bin_width: 0.1
  min_bin_count: 30
  min_bearing_distance: 0.05
  runtime_pairs: 20
