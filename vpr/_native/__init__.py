"""Private native kernels of panonav (built by scikit-build-core + nanobind).

Use the public wrappers in :mod:`vpr.holistic.backends.native` (and, above them,
:mod:`vpr.holistic.compass` and
:mod:`vpr.holistic.minwarping`); this package only re-exports the compiled extension module:

- ``WarpKernel`` (MinWarping stack + search), ``CompassKernel`` (Visual Compass);
- ``hamming_match(a, b)``: exact Hamming nearest neighbours of binary descriptors (used by
  :mod:`vpr.features.matching`);
- ``cpu_features()``: kernel ISAs this CPU supports, best first (``"avx512 avx2 scalar"``);
- ``set_isa(name)`` / ``get_isa()``: default ISA of kernels built afterwards (``""`` = best).
"""

from vpr._native._kernels import CompassKernel, WarpKernel, cpu_features, get_isa, hamming_match, set_isa

__all__ = ["CompassKernel", "WarpKernel", "cpu_features", "get_isa", "hamming_match", "set_isa"]
