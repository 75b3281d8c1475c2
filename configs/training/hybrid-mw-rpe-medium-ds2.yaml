# hybrid-mw-rpe-medium at half resolution, fine-tuned from a triplet-trained hybrid: issue 18's RPE
# measurement. Train a hybrid-mw-medium-ds2 run first and start this one from it:
#   panonav train hybrid hybrid-mw-rpe-medium-ds2 --init runs/mw-s0 --dataset DIR --out runs/rpe-s0 --seed 0
# (without --init the CNN starts untrained, and on offermann-medium the pose loss did not move in
# 200 or 800 batches: README "Hybrid MW for relative pose"). The CNN sees the panorama pooled 2 x 2
# (192 x 32), MinWarping searches 48 x 48 hypotheses; soft-argmin temperature 1.0 (half the
# full-resolution preset's 2.0: the grid's column sums run over half the width); upright pairs only
# (pose.tilted_pairs: false, as paper 000); 10 epochs x 20 batches of 8 pairs, no early stopping (the
# last epoch is the result); the pose validation on 80 fixed upright pairs. Measured on
# offermann-medium: about 3 s per batch on 2 CPU cores (2 threads), 5-6 s per batch for two runs
# side by side at training.threads 1 (about 20 min each).
kind: hybrid
name: hybrid-mw-rpe-medium-ds2
description: "hybrid MinWarping (RPE), half resolution, 200 batches; start it with --init from a hybrid-mw-medium-ds2 run"
objective: pose
model: {method: minwarping, cnn_preset: mw, downsample: 2, n_alpha: 48, n_psi: 48, fine_search: false}
pose: {pairs: 8, max_node_distance: 3.0, temperature: 1.0, min_bearing_distance: 0.05, tilted_pairs: false}
training: {epochs: 10, batches: 20, lr: 0.001, seed: 0, threads: 2, patience: null, bn_recalibration: 64,
           init: null}
validation: {positions: 80, top_k: 10, seed: 0, retrieval: null}
