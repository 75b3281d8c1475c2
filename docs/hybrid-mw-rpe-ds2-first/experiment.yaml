# issue 18, RPE line, a first look (1 seed, half resolution): the hybrid MW trained for relative pose
# (runs/rpe-ds2-s0: hybrid-mw-rpe-medium at downsample 2, 48 x 48 hypotheses, temperature 1.0,
# 40 x 20 batches, last epoch) against MinWarping with the edge filter (full 96 x 96 search) on the
# same pairs of the test split, within Lights, within No Lights and across the two.
name: rpe-ds2-first
protocol: pose
description: "hybrid MW RPE (downsample 2, 800 batches, seed 0) vs MinWarping with edge filter, test split"
seed: 0
format: auto
methods:
  - {name: minwarping-ef, method: minwarping, description: "MinWarping, edge filter, full 96 x 96 search",
     params: {edge_filter: true}}
  - {name: hybrid-mw-rpe-s0, method: hybrid-mw-rpe, group: hybrid-mw-rpe, params: {run: runs/rpe-ds2-s0}}
pose:
  split: test
  variants: [lights, no-lights]
  day: lights
  night: no-lights
  same_pairs: 300
  cross_pairs: 600
  bin_width: 0.1
  min_bin_count: 30
  min_bearing_distance: 0.05
  runtime_pairs: 20
  vector_field_setting: gantry-lab
  bootstrap: 1000
  confidence: 0.95
  baseline: minwarping-ef
