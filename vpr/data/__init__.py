"""The data contract between image producers (``sim``, hardware) and consumers (the rest of ``vpr``).

Numpy only (torch adapters import torch lazily in :mod:`vpr.data.torch_adapters`): panorama
formats with their row elevations (:mod:`~vpr.data.formats`), angle conventions
(:mod:`~vpr.data.angles`), the dataset reader (:mod:`~vpr.data.dataset`) and atomic writes
(:mod:`~vpr.data.atomic`). This is the only part of ``vpr`` that ``sim`` imports.
"""
