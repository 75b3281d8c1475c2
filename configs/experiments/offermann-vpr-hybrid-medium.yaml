# Paper 000 Fig. 17 analogue at medium scale (issue 18): hybrid models of the medium presets, three
# training seeds each (a `group` per model: the report gives the mean over seeds with the bootstrap
# interval of that mean and the seeds' range), against their edge-filtering baselines and CosPlace,
# on offermann-medium's discriminative test maps. Train first (about an hour per run on 2 CPU cores,
# measured per preset in README "Medium presets"):
#   panonav train retrieval retrieval-medium --dataset DATA --out runs/retrieval-medium
#   panonav train hybrid hybrid-vc-medium --dataset DATA --out runs/hybrid-vc-medium-s0 --seed 0
#   (and --seed 1, --seed 2 into -s1, -s2; the same for hybrid-mw-medium)
# Run paths are relative to the working directory.
name: offermann-vpr-hybrid-medium
protocol: vpr
description: "hybrid VC / MW (medium presets, 3 seeds) vs edge filtering and CosPlace, with intervals"
seed: 0
format: auto
methods:
  - {name: cosplace, method: cosplace, description: "CosPlace alone", params: {run: runs/retrieval-medium}}
  - {name: compass-ef, method: compass, description: "Visual Compass, edge filter", params: {edge_filter: true}}
  - {name: hybrid-vc-s0, method: hybrid-vc, group: hybrid-vc, params: {run: runs/hybrid-vc-medium-s0}}
  - {name: hybrid-vc-s1, method: hybrid-vc, group: hybrid-vc, params: {run: runs/hybrid-vc-medium-s1}}
  - {name: hybrid-vc-s2, method: hybrid-vc, group: hybrid-vc, params: {run: runs/hybrid-vc-medium-s2}}
  - name: minwarping-ef
    method: minwarping
    description: "MinWarping, edge filter, compass acceleration 0.3"
    params: {edge_filter: true, compass_fraction: 0.3}
  - {name: hybrid-mw-s0, method: hybrid-mw, group: hybrid-mw, params: {run: runs/hybrid-mw-medium-s0}}
  - {name: hybrid-mw-s1, method: hybrid-mw, group: hybrid-mw, params: {run: runs/hybrid-mw-medium-s1}}
  - {name: hybrid-mw-s2, method: hybrid-mw, group: hybrid-mw, params: {run: runs/hybrid-mw-medium-s2}}
vpr:
  split: test
  subsets: [illumination, tilt5-constant, tilt10-constant, rearranged-constant]
  subsampling: [2, 4, 8]
  retrieval: {name: cosplace, method: cosplace, params: {run: runs/retrieval-medium}}
  retrieval_k: 10
  n_thresholds: 100
  recall_ks: [1, 5, 10]
  similarity_bin: 0.05
  max_pairs_per_setting: 1
  bootstrap: 1000
  confidence: 0.95
