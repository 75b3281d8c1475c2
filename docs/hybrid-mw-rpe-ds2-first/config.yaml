kind: hybrid
name: hybrid-mw-rpe-ds2-long
description: "diagnosis: hybrid MW RPE at downsample 2, many batches"
objective: pose
model: {method: minwarping, cnn_preset: mw, downsample: 2, n_alpha: 48, n_psi: 48, fine_search: false}
pose: {pairs: 8, max_node_distance: 3.0, temperature: 1.0, min_bearing_distance: 0.05}
training: {epochs: 40, batches: 20, lr: 0.001, seed: 0, threads: 1, patience: null, bn_recalibration: 64}
validation: {positions: 80, top_k: 10, seed: 0, retrieval: null}
