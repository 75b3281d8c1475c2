# issue 18: hybrid-vc-medium, 3 seeds (trained with threads 1), against compass with edge filter
name: vc3-medium
protocol: vpr
description: "hybrid VC (medium preset, 3 seeds) vs compass with edge filter, test split, intervals"
seed: 0
format: auto
methods:
  - {name: compass-ef, method: compass, description: "Visual Compass, edge filter", params: {edge_filter: true}}
  - {name: hybrid-vc-s0, method: hybrid-vc, group: hybrid-vc, params: {run: runs/hybrid-vc-medium-s0}}
  - {name: hybrid-vc-s1, method: hybrid-vc, group: hybrid-vc, params: {run: runs/hybrid-vc-medium-s1}}
  - {name: hybrid-vc-s2, method: hybrid-vc, group: hybrid-vc, params: {run: runs/hybrid-vc-medium-s2}}
vpr:
  split: test
  subsets: [tilt5-constant, tilt10-constant]
  subsampling: [2, 4, 8]
  retrieval_k: 10
  n_thresholds: 100
  recall_ks: [1, 5, 10]
  similarity_bin: 0.05
  max_pairs_per_setting: 1
  bootstrap: 1000
  confidence: 0.95
