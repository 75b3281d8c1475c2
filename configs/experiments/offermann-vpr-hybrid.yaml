# Paper 000 Fig. 17 analogue on offermann-small: hybrid models against their edge-filtering baselines
# and CosPlace alone, with the trained retrieval network providing the top K = 10 candidates.
# Train first (CPU presets, ~15 min each on 2 cores):
#   panonav train retrieval retrieval-small --dataset DATA --out runs/retrieval-small
#   panonav train hybrid hybrid-vc-small --dataset DATA --out runs/hybrid-vc-small
#   panonav train hybrid hybrid-mw-small --dataset DATA --out runs/hybrid-mw-small
#   panonav train hybrid hybrid-mw-rpe-small --dataset DATA --out runs/hybrid-mw-rpe-small
# Run paths are relative to the working directory.
# The report adds the paper 000 Fig. 13-15 analogue (retrieval recall@K with and without circular
# padding), the PR AUC table of the hybrids beside their edge-filtering baselines and the Fig. 16/18
# analogue (CNN outputs as RGB). For the fine-tuning comparison add a second cosplace method whose run
# was fine-tuned (model.init_weights) or trained from scratch; with one network the report says so.
# PR AUC and Recall@K carry bootstrap intervals over queries (vpr.bootstrap replicates, seeded by
# `seed`); give several runs of one model the same `group` (e.g. training seeds) to get their mean
# with an interval (offermann-vpr-hybrid-medium does).
name: offermann-vpr-hybrid
protocol: vpr
description: "hybrid VC / MW (VPR, RPE) vs edge filtering and CosPlace (paper 000 Fig. 17)"
seed: 0
format: auto
methods:
  - {name: cosplace, method: cosplace, description: "CosPlace alone", params: {run: runs/retrieval-small}}
  - {name: compass-ef, method: compass, description: "Visual Compass, edge filter", params: {edge_filter: true}}
  - {name: hybrid-vc, method: hybrid-vc, description: "hybrid Visual Compass", params: {run: runs/hybrid-vc-small}}
  - {name: minwarping-ef, method: minwarping, description: "MinWarping, edge filter", params: {edge_filter: true}}
  - {name: hybrid-mw, method: hybrid-mw, description: "hybrid MinWarping (VPR)", params: {run: runs/hybrid-mw-small}}
  - name: hybrid-mw-rpe
    method: hybrid-mw-rpe
    description: "hybrid MinWarping trained for relative pose"
    params: {run: runs/hybrid-mw-rpe-small}
vpr:
  split: test
  subsets: null
  subsampling: [2, 4, 8]
  retrieval: {name: cosplace, method: cosplace, params: {run: runs/retrieval-small}}
  retrieval_k: 10
  n_thresholds: 100
  recall_ks: [1, 5, 10]
  similarity_bin: 0.05
  max_pairs_per_setting: 2
  bootstrap: 1000
  confidence: 0.95
