"""Backends of the holistic methods: ``native`` (C++ SIMD kernel, :mod:`~.native`) and ``torch``
(batched, differentiable: :mod:`~.torch_planes`, :mod:`~.torch_search`, :mod:`~.torch_modules`)."""
