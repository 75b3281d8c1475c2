"""Private native kernels of panonav (built by scikit-build-core + nanobind).

Use the public wrappers in :mod:`vpr.holistic.backends.native` (and, above them,
:mod:`vpr.holistic.compass` and
:mod:`vpr.holistic.minwarping`); this package only re-exports the compiled extension module:

- ``WarpKernel`` (MinWarping stack + search), ``CompassKernel`` (Visual Compass);
- ``nsad_planes``, ``grid_min_scores``, ``pair_min_scores``, ``grid_winners``,
  ``grid_softmin_scores``, ``grid_softmin_grad``, ``nonzero_positions``: float32 kernels of the
  torch backend's CPU path: the NSAD scale planes, the hard-min grid search and fine-search pairs,
  the winning stack entries their backward scatters to, the soft-min grid search and its gradient,
  and the nonzero entries of the stack's gradient (used by
  :mod:`vpr.holistic.backends.torch_planes` and ``torch_search``);
- ``hamming_match(a, b)``: exact Hamming nearest neighbours of binary descriptors (used by
  :mod:`vpr.features.matching`);
- ``opengv_errors``, ``planar_two_point``, ``ransac_two_point``: OpenGV's reprojection error, the
  planar two-point solver and the two-point RANSAC loop on bearing vectors (the native path of
  :mod:`vpr.features.ransac`);
- ``cpu_features()``: kernel ISAs this CPU supports, best first (``"avx512 avx2 scalar"``).

Each kernel object chooses its ISA when it is built (argument ``isa``, ``""`` = the best this CPU
supports); there is no process-wide setting.
"""

from vpr._native._kernels import (
    CompassKernel,
    WarpKernel,
    cpu_features,
    grid_min_scores,
    grid_softmin_grad,
    grid_softmin_scores,
    grid_winners,
    hamming_match,
    nonzero_positions,
    nsad_planes,
    opengv_errors,
    pair_min_scores,
    planar_two_point,
    ransac_two_point,
)

__all__ = ["CompassKernel", "WarpKernel", "cpu_features", "grid_min_scores", "grid_softmin_grad",
           "grid_softmin_scores", "grid_winners", "hamming_match",
           "nonzero_positions", "nsad_planes", "opengv_errors", "pair_min_scores", "planar_two_point",
           "ransac_two_point"]
