# Visual place recognition, paper 000 protocol (Offermann): retrieval (exhaustive here; a learned
# retriever plugs in under vpr.learning.retrieval), then spatial verification with the Visual Compass and
# MinWarping on raw and edge-filtered (EF) images; PR AUC per appearance subset and grid spacing
# (Fig. 17 layout), PR curves, similarity over distance (Fig. 19). Sample sizes are reduced (see
# max_pairs_per_setting) so that offermann-small finishes in under 15 minutes on 2 cores.
name: offermann-vpr
protocol: vpr
description: "PR AUC of the Visual Compass and MinWarping, raw and edge-filtered (paper 000 protocol)"
seed: 0
format: auto
methods:
  - name: compass-ef
    method: compass
    description: "Visual Compass, edge filter"
    params: {edge_filter: true}
  - name: compass-raw
    method: compass
    description: "Visual Compass on raw images"
    params: {edge_filter: false}
  - name: minwarping-ef
    method: minwarping
    description: "MinWarping, edge filter, compass acceleration 0.3"
    params: {edge_filter: true, compass_fraction: 0.3}
  - name: minwarping-raw
    method: minwarping
    description: "MinWarping on raw images, compass acceleration 0.3"
    params: {edge_filter: false, compass_fraction: 0.3}
vpr:
  split: test
  subsets: null             # all appearance subsets the dataset defines
  subsampling: [2, 4, 8]    # 10, 20, 40 cm on the 5 cm grid
  retrieval: {name: exhaustive, method: exhaustive}
  retrieval_k: null         # keep every map image (paper: K = 10 after CosPlace)
  n_thresholds: 100
  recall_ks: [1, 5, 10]
  similarity_bin: 0.05
  max_pairs_per_setting: 2   # per (subset, setting), evenly spread; null = all pairs (the paper).
                            # 2 keeps offermann-small under 15 min on 2 cores (pano384 colour costs
                            # ~10-20 ms per image distance per method here)
