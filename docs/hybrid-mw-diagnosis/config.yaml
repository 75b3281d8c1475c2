# Reproduce: panonav train hybrid docs/hybrid-mw-diagnosis/config.yaml --dataset DATA/offermann-medium --out RUN
# (2 threads, about 45 min here; metrics.csv and curves.png are that run's, README "Hybrid MW and tilted positives")
kind: hybrid
name: hybrid-mw-ds2-long
description: "diagnosis (issue 18): hybrid MW at downsample 2 (192 x 32, 48 x 48 hypotheses), 60 batches per epoch, no early stopping"
objective: triplet
model: {method: minwarping, cnn_preset: mw, downsample: 2, n_alpha: 48, n_psi: 48, fine_search: true,
        fine_samples: 1024, fine_std: 0.03}
loss: {margin: 0.2}
sampling: {triplets: 4, negatives: 2, negative_min_spacings: 1.5, tilted_positives: false}
training: {epochs: 16, batches: 60, lr: 0.001, seed: 0, threads: 2, patience: null, bn_recalibration: 64}
validation: {positions: 40, top_k: 10, seed: 0, retrieval: null}
