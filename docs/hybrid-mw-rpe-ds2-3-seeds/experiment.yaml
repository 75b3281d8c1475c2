# issue 18, RPE line, 3 seeds at half resolution: hybrid-mw-rpe-medium-ds2 started with --init from
# the three hybrid-mw-medium-ds2 triplet runs (runs/mw-ds2-long = seed 0, runs/mw-ds2-s1, runs/mw-ds2-s2;
# RPE seed N from triplet seed N: runs/rpe-up-init-sN), against MinWarping with the edge filter
# (full resolution, 96 x 96; and at the hybrids' resolution and search, downsample 2, 48 x 48) and
# against the triplet runs they start from, on the same pairs of the test split (within Lights,
# within No Lights and across the two).
# Run from a folder whose runs/ holds the six runs:
#   panonav evaluate docs/hybrid-mw-rpe-ds2-3-seeds/experiment.yaml --dataset DATA --out OUT
name: rpe-ds2-3-seeds
protocol: pose
description: "hybrid MW RPE (downsample 2, fine-tuned from the triplet hybrids, 3 seeds) vs MinWarping with edge filter, test split"
seed: 0
format: auto
methods:
  - {name: minwarping-ef, method: minwarping, description: "MinWarping, edge filter, full 96 x 96 search",
     params: {edge_filter: true}}
  - {name: minwarping-ef-ds2, method: minwarping, description: "MinWarping, edge filter, downsample 2, 48 x 48",
     params: {edge_filter: true, downsample: 2, n_alpha: 48, n_psi: 48}}
  - {name: rpe-s0, method: hybrid-mw-rpe, group: hybrid-mw-rpe, params: {run: runs/rpe-up-init-s0}}
  - {name: rpe-s1, method: hybrid-mw-rpe, group: hybrid-mw-rpe, params: {run: runs/rpe-up-init-s1}}
  - {name: rpe-s2, method: hybrid-mw-rpe, group: hybrid-mw-rpe, params: {run: runs/rpe-up-init-s2}}
  - {name: triplet-s0, method: hybrid-mw, group: hybrid-mw-triplet, params: {run: runs/mw-ds2-long}}
  - {name: triplet-s1, method: hybrid-mw, group: hybrid-mw-triplet, params: {run: runs/mw-ds2-s1}}
  - {name: triplet-s2, method: hybrid-mw, group: hybrid-mw-triplet, params: {run: runs/mw-ds2-s2}}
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
