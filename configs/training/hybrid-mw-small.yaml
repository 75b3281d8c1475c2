# hybrid-mw reduced to finish within 15 minutes on 2 CPU cores on offermann-small: 4x4 average-pooled
# input (16 x 96 features), 24 filters, 48 x 48 hypotheses, fine search with 256 samples,
# 4 epochs x 25 batches, 60 validation positions.
kind: hybrid
name: hybrid-mw-small
description: "hybrid MinWarping (VPR), CPU-sized"
objective: triplet
model: {method: minwarping, cnn_preset: mw, downsample: 4, cnn: {filters: 24}, n_alpha: 48, n_psi: 48,
        fine_search: true, fine_samples: 256, fine_std: 0.03}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5}
training: {epochs: 4, batches: 25, lr: 0.001, seed: 0, threads: 2}
validation: {positions: 60, top_k: 10, seed: 0, retrieval: null}
