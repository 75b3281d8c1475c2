# issue 18: the three hybrid MW runs of experiment.yaml (downsample 2, 48 x 48 hypotheses) against
# MinWarping with the edge filter at the *same* resolution and search (params.downsample: 2: the
# panoramas average-pooled 2 x 2, as the hybrids pool their CNN input; 48 x 48 hypotheses), test
# split, illumination subset. ../experiment.yaml compares them with the full-resolution edge filter.
# Run from a folder whose runs/ holds the three runs:
#   panonav evaluate docs/hybrid-mw-ds2-3-seeds/same-resolution/experiment.yaml --dataset DATA --out OUT
name: mw3-ds2-base
protocol: vpr
description: "hybrid MW (downsample 2, 960 batches, 3 seeds) vs MinWarping with edge filter at the same resolution, test split, illumination"
seed: 0
format: auto
methods:
  - {name: minwarping-ef-ds2, method: minwarping, description: "MinWarping, edge filter, downsample 2, 48 x 48 (the hybrids' resolution and search)",
     params: {edge_filter: true, downsample: 2, n_alpha: 48, n_psi: 48}}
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
