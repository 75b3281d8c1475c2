# hybrid-mw-medium (full resolution, 96 x 96 hypotheses with the fine search) as the second stage
# after a hybrid-mw-medium-ds2 run. The CNN is fully convolutional, so start it from that run's CNN:
#   panonav train hybrid hybrid-mw-medium-from-ds2 --init runs/mw-ds2-s0 --dataset DIR --out runs/mw-full-s0 --seed 0
# On offermann-medium the half-resolution CNN already beats the edge filter at full resolution as
# it is (validation PR AUC 0.856 after batch-norm recalibration at full resolution, against 0.783
# for MinWarping with the edge filter on the same 80-position draw), and 10 full-resolution batches
# more gave 0.884 / 0.898 / 0.935 for three seeds (README "Hybrid MW at full resolution"). One
# epoch of 10 batches (about 2 min on 2 CPU cores at 10-12 s per batch), then the recalibration
# and the validation (about 3 min); the edge filter's validation figure is not recomputed
# (validation.baseline: false). Without --init this is a short, untrained hybrid-mw-medium.
kind: hybrid
name: hybrid-mw-medium-from-ds2
description: "hybrid MinWarping (VPR), full resolution, 10 batches; start it with --init from a hybrid-mw-medium-ds2 run"
objective: triplet
model: {method: minwarping, cnn_preset: mw, downsample: 1, n_alpha: 96, n_psi: 96, fine_search: true,
        fine_samples: 1024, fine_std: 0.03}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5, tilted_positives: false}
training: {epochs: 1, batches: 10, lr: 0.001, seed: 0, threads: 2, patience: null, bn_recalibration: 64,
           init: null}
validation: {positions: 80, top_k: 10, seed: 0, retrieval: null, baseline: false}
