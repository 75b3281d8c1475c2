"""Learned retrieval (paper 000): CosPlace-style descriptors with circular padding, LMCL training,
nearest-neighbour search. Submodules: :mod:`~vpr.retrieval.model`, :mod:`~vpr.retrieval.loss`,
:mod:`~vpr.retrieval.train`, :mod:`~vpr.retrieval.search`. Importing them imports torch.
"""
