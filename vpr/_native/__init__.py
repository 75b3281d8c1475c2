"""Private native kernels of panonav (built by scikit-build-core + nanobind).

Use the public wrappers in :mod:`vpr.compass` and :mod:`vpr.minwarping`; this package only
re-exports the compiled extension module.
"""

from vpr._native._kernels import *  # noqa: F403
