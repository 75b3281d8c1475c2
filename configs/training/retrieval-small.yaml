# retrieval reduced to finish within 15 minutes on 2 CPU cores on offermann-small: ResNet-18,
# batches of 16, 8 epochs x 12 batches, higher learning rate (training from scratch).
kind: retrieval
name: retrieval-small
description: "CosPlace-style retrieval, CPU-sized"
model: {backbone: resnet18, fc_dim: 512, circular: true, height_padding: zeros, gem_p: 3.0, init_weights: null}
loss: {s: 30.0, m: 0.4}
augmentation: {brightness: 0.2, contrast: 0.2, saturation: 0.2, hue: 0.0}
training: {epochs: 8, batches: 12, batch_size: 16, lr: 0.001, classifier_lr: 0.01, seed: 0, threads: 2}
validation: {top_k: 10, spacing: 0.2}
