# Paper 000 "Influence of the triplet loss margin": the hybrid Visual Compass trained with
# delta in {0.2, 0.4, 0.6, 0.8, 1.0}; one run per value in RUN_DIR/margin-<delta>. CPU-sized like
# hybrid-vc-small (set downsample: 1, epochs: 30, batches: 200 for the paper's setup on a GPU).
kind: hybrid
name: hybrid-vc-margin-sweep
description: "triplet margin sweep of the hybrid Visual Compass"
objective: triplet
model: {method: compass, cnn_preset: vc, downsample: 4}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5}
training: {epochs: 5, batches: 40, lr: 0.001, seed: 0, threads: 2}
validation: {positions: 60, top_k: 10, seed: 0, retrieval: null}
sweep: {key: loss.margin, values: [0.2, 0.4, 0.6, 0.8, 1.0]}
