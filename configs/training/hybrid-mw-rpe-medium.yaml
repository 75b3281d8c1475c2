# hybrid-mw-rpe between -small and the paper preset (full-resolution input, 96 x 96 hypotheses, the
# paper's network), up to 8 epochs x 12 batches with early stopping on the validation pose error
# (val_pose_error_deg: the mean of the median rotation and bearing errors of MinWarping on 80 fixed
# validation pairs; patience 3, best.pt = the epoch with the smallest error). A short run (threads 1,
# with three other trainings on 2 cores) took 87 s per batch; the pose validation takes about 55 s
# per epoch (the former VPR validation 285 s): about 2.5 h for the whole run at that load (README
# "Medium presets"); the pose loss makes a batch dearer than hybrid-mw-medium's.
# training.bn_recalibration: every checkpoint stores batch-norm statistics recomputed over 64
# training images (momentum 0.01 leaves most of the initial statistics in place after a few hundred
# batches; README "Medium presets", diagnosis).
kind: hybrid
name: hybrid-mw-rpe-medium
description: "hybrid MinWarping (RPE), full resolution, early stopping"
objective: pose
model: {method: minwarping, cnn_preset: mw, downsample: 1, n_alpha: 96, n_psi: 96, fine_search: false}
pose: {pairs: 8, max_node_distance: 3.0, temperature: 2.0, min_bearing_distance: 0.05}
training: {epochs: 8, batches: 12, lr: 0.001, seed: 0, threads: 2, patience: 3, bn_recalibration: 64}
validation: {positions: 80, top_k: 10, seed: 0, retrieval: null}
