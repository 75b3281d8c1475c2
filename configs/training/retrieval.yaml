# CosPlace-style retrieval (paper 000): ResNet-50 (weights=None: from scratch, or set
# model.init_weights to a state_dict file to fine-tune), circular padding along the width, GeM, FC to
# 512, LMCL s = 30, m = 0.4, one head per training setting, colour jitter 0.2 without hue,
# 100 epochs x 200 batches of 32, the epoch with the best validation recall@10 is kept.
kind: retrieval
name: retrieval
description: "paper 000 CosPlace-style retrieval, ResNet-50 (from scratch or a given state_dict)"
model: {backbone: resnet50, fc_dim: 512, circular: true, height_padding: zeros, gem_p: 3.0, init_weights: null}
loss: {s: 30.0, m: 0.4}
augmentation: {brightness: 0.2, contrast: 0.2, saturation: 0.2, hue: 0.0}
training: {epochs: 100, batches: 200, batch_size: 32, lr: 0.0001, classifier_lr: 0.01, seed: 0, threads: 2}
validation: {top_k: 10, spacing: 0.2}
