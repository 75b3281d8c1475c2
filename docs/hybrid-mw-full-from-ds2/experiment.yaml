# issue 18, a first look at full resolution: hybrid-mw-medium-from-ds2 (downsample 1, 96 x 96,
# the hybrid-mw-medium model) started with --init from each half-resolution triplet run
# (runs/mw-ds2-long = seed 0, runs/mw-ds2-s1, runs/mw-ds2-s2) and trained 10 batches more
# (runs/mw-full-init-sN, seed N), against MinWarping with the edge filter, test split, illumination
# subset, 2 of the 6 variant pairs of each setting (at full resolution a pair costs about 1 min per
# method here; max_pairs_per_setting: null scores all 6).
# Run from a folder whose runs/ holds the runs:
#   panonav evaluate docs/hybrid-mw-full-from-ds2/experiment.yaml --dataset DATA --out OUT
name: mw-full-first
protocol: vpr
description: "hybrid MW at full resolution, started from the half-resolution run, vs MinWarping with edge filter, test split, illumination"
seed: 0
format: auto
methods:
  - {name: minwarping-ef, method: minwarping, description: "MinWarping, edge filter, full 96 x 96 search",
     params: {edge_filter: true}}
  - {name: hybrid-mw-full-s0, method: hybrid-mw, group: hybrid-mw-full, params: {run: runs/mw-full-init-s0}}
  - {name: hybrid-mw-full-s1, method: hybrid-mw, group: hybrid-mw-full, params: {run: runs/mw-full-init-s1}}
  - {name: hybrid-mw-full-s2, method: hybrid-mw, group: hybrid-mw-full, params: {run: runs/mw-full-init-s2}}
vpr:
  split: test
  subsets: [illumination]
  subsampling: [2, 4, 8]
  retrieval_k: 10
  n_thresholds: 100
  recall_ks: [1, 5, 10]
  similarity_bin: 0.05
  max_pairs_per_setting: 2
  bootstrap: 1000
  confidence: 0.95
