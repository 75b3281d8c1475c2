# hybrid-mw cut down to train in about a minute on 2 CPU cores (the checkpoint `make demo` trains on
# the homing-tiny dataset and then runs in the homing loop): 4x4 average-pooled input (12 x 72
# features of pano288), 3 conv layers of 16 filters, 36 x 36 hypotheses, fine search with 64
# samples, 3 epochs x 20 batches, 30 validation positions. A demonstration model, not a good one.
kind: hybrid
name: hybrid-mw-tiny
description: "hybrid MinWarping (VPR), tiny: the demo's checkpoint"
objective: triplet
model: {method: minwarping, cnn_preset: mw, downsample: 4, cnn: {filters: 16, layers: 3}, n_alpha: 36,
        n_psi: 36, fine_search: true, fine_samples: 64, fine_std: 0.03}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5}
training: {epochs: 3, batches: 20, lr: 0.002, seed: 0, threads: 2}
validation: {positions: 30, top_k: 10, seed: 0, retrieval: null}
