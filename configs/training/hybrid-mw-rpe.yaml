# Hybrid MinWarping for relative pose estimation (paper 000 "MW RPE"): same network, trained on the
# pose error through a soft-argmin over the 96 x 96 hypothesis grid (vpr/hybrid/pose_training.py).
kind: hybrid
name: hybrid-mw-rpe
description: "hybrid MinWarping trained for relative pose estimation"
objective: pose
model: {method: minwarping, cnn_preset: mw, downsample: 1, n_alpha: 96, n_psi: 96, fine_search: false}
pose: {pairs: 8, max_node_distance: 3.0, temperature: 2.0, min_bearing_distance: 0.05}
training: {epochs: 30, batches: 200, lr: 0.001, seed: 0, threads: 2}
validation: {positions: 100, top_k: 10, seed: 0, retrieval: null}
