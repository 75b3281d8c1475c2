# hybrid-mw between -small and the paper preset, for offermann-medium on 2 CPU cores: full-resolution
# input (downsample 1), the paper's network (6 x 40 filters, kernel 7 x 5), 96 x 96 hypotheses with the
# fine search (1024 samples, std 0.03 w) as published; positives from other illuminations of the
# node only, as in the paper (tilted positives, which the hybrid VC preset uses, lie farther than
# the negatives for MinWarping: README "Hybrid MW and tilted positives").
# Length: the MW hybrid needs far more batches than the VC hybrid before its validation figure
# moves (README "Hybrid MW and tilted positives": the untrained CNN + MinWarping ranks triplets at
# chance; downsample-2 diagnosis runs passed the edge filter's validation figure after 180-660
# batches, depending on the seed), so this preset runs up to 20 epochs x 40 batches (800 batches, 13 % of
# the paper's 6000) with early stopping only after 5 epochs (200 batches) without a better
# validation PR AUC (best.pt is kept and evaluated), 80 validation positions.
# training.bn_recalibration: every checkpoint stores batch-norm statistics recomputed over 64
# training images (momentum 0.01 leaves most of the initial statistics in place after a few hundred
# batches; README "Medium presets", diagnosis).
kind: hybrid
name: hybrid-mw-medium
description: "hybrid MinWarping (VPR), full resolution, 800 batches, early stopping"
objective: triplet
model: {method: minwarping, cnn_preset: mw, downsample: 1, n_alpha: 96, n_psi: 96, fine_search: true,
        fine_samples: 1024, fine_std: 0.03}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5, tilted_positives: false}
training: {epochs: 20, batches: 40, lr: 0.001, seed: 0, threads: 2, patience: 5, bn_recalibration: 64}
validation: {positions: 80, top_k: 10, seed: 0, retrieval: null}
