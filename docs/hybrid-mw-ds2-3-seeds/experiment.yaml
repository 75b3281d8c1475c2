# issue 18: the hybrid MW of docs/hybrid-mw-diagnosis/config.yaml (downsample 2, 16 x 60 batches, the
# last epoch kept; seed 0 with 2 threads, seeds 1 and 2 with threads 1) against MinWarping with the
# edge filter at full resolution (the full 96 x 96 search, as the validation baseline), test split,
# illumination subset (paper 000: hybrid MW ahead of MW-EF under illumination change).
# Run from a folder whose runs/ holds the three runs:  panonav evaluate docs/hybrid-mw-ds2-3-seeds/experiment.yaml --dataset DATA --out OUT
name: mw3-ds2
protocol: vpr
description: "hybrid MW (downsample 2, 960 batches, 3 seeds) vs MinWarping with edge filter, test split, illumination"
seed: 0
format: auto
methods:
  - {name: minwarping-ef, method: minwarping, description: "MinWarping, edge filter, full 96 x 96 search",
     params: {edge_filter: true}}
  - {name: hybrid-mw-s0, method: hybrid-mw, group: hybrid-mw, params: {run: runs/mw-ds2-long}}
  - {name: hybrid-mw-s1, method: hybrid-mw, group: hybrid-mw, params: {run: runs/mw-ds2-s1}}
  - {name: hybrid-mw-s2, method: hybrid-mw, group: hybrid-mw, params: {run: runs/mw-ds2-s2}}
vpr:
  split: test
  subsets: [illumination]
  subsampling: [2, 4, 8]
  retrieval_k: 10
  n_thresholds: 100
  recall_ks: [1, 5, 10]
  similarity_bin: 0.05
  max_pairs_per_setting: null   # all 6 illumination pairs of each setting
  bootstrap: 1000
  confidence: 0.95
