# hybrid-mw-medium at half resolution, the config of issue 18's 3-seed hybrid MW measurement (README
# "Hybrid MW and tilted positives"; docs/hybrid-mw-diagnosis/config.yaml is seed 0's run of it): the
# CNN sees the 384 x 64 panorama pooled 2 x 2 (192 x 32) and MinWarping searches 48 x 48 hypotheses
# with the fine search (1024 samples, std 0.03 w) as published, so a batch costs about a quarter of
# the full-resolution preset's. 16 epochs x 60 batches (960 batches; the MW hybrid passed the edge
# filter's validation figure after 180-660 batches, depending on the seed), no early stopping (the
# last epoch is the result), 40 validation positions. Measured on offermann-medium: 2.3 s per batch
# and about 45 min in all on 2 CPU cores (2 threads); 5.5 s per batch, about 1.6 h each, for two runs
# side by side with training.threads 1.
# Positives from other illuminations of the node only, as in the paper.
kind: hybrid
name: hybrid-mw-medium-ds2
description: "hybrid MinWarping (VPR), half resolution, 960 batches, under an hour"
objective: triplet
model: {method: minwarping, cnn_preset: mw, downsample: 2, n_alpha: 48, n_psi: 48, fine_search: true,
        fine_samples: 1024, fine_std: 0.03}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5, tilted_positives: false}
training: {epochs: 16, batches: 60, lr: 0.001, seed: 0, threads: 2, patience: null, bn_recalibration: 64}
validation: {positions: 40, top_k: 10, seed: 0, retrieval: null}
