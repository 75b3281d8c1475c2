"""Hybrid models (paper 000): a preprocessing CNN trained end-to-end through the Visual Compass or
MinWarping (torch backend), triplet / relative-pose training, and their evaluation plug-ins.

Submodules: :mod:`~vpr.learning.hybrid.cnn` (the network), :mod:`~vpr.learning.hybrid.models` (CNN + method),
:mod:`~vpr.learning.triplets` (sampling and loss), :mod:`~vpr.learning.hybrid.train` (the training loop),
:mod:`~vpr.learning.hybrid.pose_training` (relative-pose variant), :mod:`~vpr.learning.cli` (CLI).
Importing this package imports torch.
"""
