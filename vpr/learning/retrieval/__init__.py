"""Learned retrieval (paper 000): CosPlace-style descriptors with circular padding, LMCL training,
nearest-neighbour search. Submodules: :mod:`~vpr.learning.retrieval.model`,
:mod:`~vpr.learning.retrieval.loss`,
:mod:`~vpr.learning.retrieval.train`, :mod:`~vpr.learning.retrieval.search`. Importing them imports torch.
"""
