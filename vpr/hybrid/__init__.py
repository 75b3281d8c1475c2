"""Hybrid models (paper 000): a preprocessing CNN trained end-to-end through the Visual Compass or
MinWarping (torch backend), triplet / relative-pose training, and their evaluation plug-ins.

Submodules: :mod:`~vpr.hybrid.cnn` (the network), :mod:`~vpr.hybrid.models` (CNN + method),
:mod:`~vpr.hybrid.triplets` (sampling and loss), :mod:`~vpr.hybrid.train` (the training loop),
:mod:`~vpr.hybrid.pose_training` (relative-pose variant), :mod:`~vpr.hybrid.commands` (CLI).
Importing this package imports torch.
"""
