# hybrid-vc reduced to finish within 15 minutes on 2 CPU cores on offermann-small: 4x4 average-pooled
# input (16 x 96 features), 5 epochs x 40 batches, 60 validation positions. Architecture otherwise as
# the paper (6 x 40 filters, kernel 7 x 3).
kind: hybrid
name: hybrid-vc-small
description: "hybrid Visual Compass, CPU-sized"
objective: triplet
model: {method: compass, cnn_preset: vc, downsample: 4}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5}
training: {epochs: 5, batches: 40, lr: 0.001, seed: 0, threads: 2}
validation: {positions: 60, top_k: 10, seed: 0, retrieval: null}
