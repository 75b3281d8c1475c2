"""Evaluation of relative pose (paper 001) and visual place recognition (paper 000) on grid datasets.

- :mod:`.config`: experiment configs (``configs/experiments/*.yaml``), validated.
- :mod:`.methods`: the registry through which configs name methods and retrieval stages.
- :mod:`.data`: one panorama format of a dataset (over :mod:`vpr.data.dataset`).
- :mod:`.pose`, :mod:`.vpr`: the two protocols (the VPR one selects appearance subsets and subsamples).
- :mod:`.report`, :mod:`.report_vpr`, :mod:`.plots`, :mod:`.findings`: Markdown/CSV/PNG reports with
  the papers' numbers and the papers' qualitative findings checked on the results.
- :mod:`.runner`: :func:`evaluate`, the library side of ``panonav evaluate``;
  :mod:`.cli`: the CLI command (``register(subparsers)``).
"""

from __future__ import annotations

from vpr.evaluation.runner import evaluate

__all__ = ["evaluate"]
