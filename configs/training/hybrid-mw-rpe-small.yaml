# hybrid-mw-rpe reduced for 2 CPU cores (same reductions as hybrid-mw-small, no fine search).
kind: hybrid
name: hybrid-mw-rpe-small
description: "hybrid MinWarping (RPE), CPU-sized"
objective: pose
model: {method: minwarping, cnn_preset: mw, downsample: 4, cnn: {filters: 24}, n_alpha: 48, n_psi: 48,
        fine_search: false}
pose: {pairs: 8, max_node_distance: 3.0, temperature: 2.0, min_bearing_distance: 0.05}
training: {epochs: 4, batches: 25, lr: 0.001, seed: 0, threads: 2}
validation: {positions: 60, top_k: 10, seed: 0, retrieval: null}
