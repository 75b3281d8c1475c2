# retrieval between -small and the paper preset, for offermann-medium on 2 CPU cores: ResNet-18 from
# scratch with circular padding, full-resolution input, batches of 16, up to 20 epochs x 20 batches
# with early stopping on the validation recall@10 (patience 4; best.pt is kept and evaluated).
# Measured from a short run on offermann-medium (2 busy cores): 5.3 s per batch, 12.5 s validation
# per epoch, 30 s start: about 40 min at most (README "Medium presets").
kind: retrieval
name: retrieval-medium
description: "CosPlace-style retrieval, ResNet-18, early stopping"
model: {backbone: resnet18, fc_dim: 512, circular: true, height_padding: zeros, gem_p: 3.0, init_weights: null}
loss: {s: 30.0, m: 0.4}
augmentation: {brightness: 0.2, contrast: 0.2, saturation: 0.2, hue: 0.0}
training: {epochs: 20, batches: 20, batch_size: 16, lr: 0.001, classifier_lr: 0.01, seed: 0, threads: 2,
           patience: 4}
validation: {top_k: 10, spacing: 0.2}
