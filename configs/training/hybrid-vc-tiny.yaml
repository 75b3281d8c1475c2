# hybrid-vc cut down like hybrid-mw-tiny (the demo's compass checkpoint): 4x4 average-pooled input,
# 3 conv layers of 16 filters, 3 epochs x 20 batches, 30 validation positions.
kind: hybrid
name: hybrid-vc-tiny
description: "hybrid Visual Compass, tiny: the demo's checkpoint"
objective: triplet
model: {method: compass, cnn_preset: vc, downsample: 4, cnn: {filters: 16, layers: 3}}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5}
training: {epochs: 3, batches: 20, lr: 0.002, seed: 0, threads: 2}
validation: {positions: 30, top_k: 10, seed: 0, retrieval: null}
