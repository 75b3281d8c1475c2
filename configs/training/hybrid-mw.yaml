# Hybrid MinWarping (paper 000): CNN kernel 7 x 5, MinWarping 96 x 96 hypotheses with the fine search
# (1024 samples, std 0.03 w) during training, triplet loss delta 0.2, 30 epochs x 200 batches.
kind: hybrid
name: hybrid-mw
description: "paper 000 hybrid MinWarping (VPR)"
objective: triplet
model: {method: minwarping, cnn_preset: mw, downsample: 1, n_alpha: 96, n_psi: 96, fine_search: true,
        fine_samples: 1024, fine_std: 0.03}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5}
training: {epochs: 30, batches: 200, lr: 0.001, seed: 0, threads: 2}
validation: {positions: 100, top_k: 10, seed: 0, retrieval: null}
