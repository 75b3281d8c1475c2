# Hybrid Visual Compass (paper 000): CNN 6 x 40 filters, kernel 7 x 3, trained end to end through the
# compass with the triplet loss (delta 0.2, m = 4 triplets of 1 positive + 2 negatives), 30 epochs x
# 200 batches, full-resolution images. Meant for a GPU (--device cuda); on 2 CPU cores use hybrid-vc-small.
kind: hybrid
name: hybrid-vc
description: "paper 000 hybrid Visual Compass"
objective: triplet
model: {method: compass, cnn_preset: vc, downsample: 1}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5}
training: {epochs: 30, batches: 200, lr: 0.001, seed: 0, threads: 2}
validation: {positions: 100, top_k: 10, seed: 0, retrieval: null}
