"""Learning: what the trainers share and the trainers themselves.

Shared: :mod:`~vpr.learning.fit` (the one training loop: checkpoints, exact resume, curves,
progress), :mod:`~vpr.learning.runs` (run folders, configs, checkpoints), :mod:`~vpr.learning.images`
(dataset splits in memory), :mod:`~vpr.learning.triplets` (triplet sampling and loss) and
:mod:`~vpr.learning.validation` (the per-epoch validation estimates). Trainers:
:mod:`vpr.learning.hybrid` (CNN + compass/MinWarping) and :mod:`vpr.learning.retrieval`
(CosPlace-style retrieval)."""
