"""Learning: what the trainers share (run folders, triplets, validation) and the trainers
themselves: :mod:`vpr.learning.hybrid` (CNN + compass/MinWarping) and
:mod:`vpr.learning.retrieval` (CosPlace-style retrieval)."""
