# hybrid-mw between -small and the paper preset, for offermann-medium on 2 CPU cores: full-resolution
# input (downsample 1), the paper's network (6 x 40 filters, kernel 7 x 5), 96 x 96 hypotheses with the
# fine search (1024 samples, std 0.03 w) as published; positives from other illuminations of the
# node only, as in the paper (tilted positives, which the hybrid VC preset uses, lie farther than
# the negatives for MinWarping: README "Hybrid MW and tilted positives", where the runs still stall
# without them); up to 8 epochs x 12 batches with early stopping (3 epochs
# without a better validation PR AUC; best.pt is kept and evaluated), 80 validation positions. Measured from a short run on
# offermann-medium (2 busy cores): 24.6 s per batch, 147 s validation per epoch, 57 s start: about
# 60 min at most (README "Medium presets").
# training.bn_recalibration: every checkpoint stores batch-norm statistics recomputed over 64
# training images (momentum 0.01 leaves most of the initial statistics in place after a few hundred
# batches; README "Medium presets", diagnosis).
kind: hybrid
name: hybrid-mw-medium
description: "hybrid MinWarping (VPR), full resolution, early stopping (about an hour on 2 CPU cores)"
objective: triplet
model: {method: minwarping, cnn_preset: mw, downsample: 1, n_alpha: 96, n_psi: 96, fine_search: true,
        fine_samples: 1024, fine_std: 0.03}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5, tilted_positives: false}
training: {epochs: 8, batches: 12, lr: 0.001, seed: 0, threads: 2, patience: 3, bn_recalibration: 64}
validation: {positions: 80, top_k: 10, seed: 0, retrieval: null}
