# Paper 000 protocol on offermann-medium (issue 18): the baselines of the hybrid models (Visual Compass
# and MinWarping with the edge filter) on the discriminative 15 x 21 test maps, exhaustive retrieval,
# bootstrap intervals over queries (1000 replicates, seeded by `seed`). Four subsets and one variant
# pair per (subset, setting) keep it near 25 minutes on 2 busy cores (pano384 colour costs ~7 ms per
# image distance for the compass and ~10 ms for MinWarping with compass acceleration 0.3 here);
# numbers: README "Discriminative maps".
name: offermann-vpr-medium
protocol: vpr
description: "edge-filtering baselines on offermann-medium's test maps, with bootstrap intervals"
seed: 0
format: auto
methods:
  - {name: compass-ef, method: compass, description: "Visual Compass, edge filter", params: {edge_filter: true}}
  - name: minwarping-ef
    method: minwarping
    description: "MinWarping, edge filter, compass acceleration 0.3"
    params: {edge_filter: true, compass_fraction: 0.3}
vpr:
  split: test
  subsets: [illumination, tilt5-constant, tilt10-constant, rearranged-constant]
  subsampling: [2, 4, 8]    # 10, 20, 40 cm: maps of 77, 24 and 6 nodes
  retrieval: {name: exhaustive, method: exhaustive}
  retrieval_k: null
  n_thresholds: 100
  recall_ks: [1, 5, 10]
  similarity_bin: 0.05
  max_pairs_per_setting: 1
  bootstrap: 1000
  confidence: 0.95
