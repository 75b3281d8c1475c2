"""Backends of the holistic methods and their one registry.

Every backend implements the protocol of :mod:`~.base` (``stack(snapshot, current) -> Stack`` with
``compass_sums``, ``search`` -> ``SearchResult`` and ``scores``, plus batched searches over N maps)
and is registered here by name: ``native`` (C++ SIMD kernel, :mod:`~.native`), ``torch``
(:mod:`~.torch_backend` over :mod:`~.torch_planes` / :mod:`~.torch_search`; the differentiable
modules are :mod:`~.torch_modules`) and ``numpy`` (the float64 reference, :mod:`~.numpy_backend`).
:class:`vpr.holistic.minwarping.MinWarping`, :class:`vpr.holistic.compass.VisualCompass`, the CLI
and the benchmark all pick backends through :func:`make_backend`.

Entries are ``"module:attribute"`` strings resolved on first use, so listing the names imports
neither torch nor the extension.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING

from vpr.checks import check_choice

if TYPE_CHECKING:
    from vpr.holistic.backends.base import Backend, BackendSetup

__all__ = ["backend_names", "check_backend", "make_backend", "register_backend"]

_REGISTRY: dict[str, str | Callable[..., Backend]] = {
    "native": "vpr.holistic.backends.native:make_backend",
    "torch": "vpr.holistic.backends.torch_backend:TorchBackend",
    "numpy": "vpr.holistic.backends.numpy_backend:NumpyBackend",
}

_INSTALL_HINT = {
    "native": "build the extension with `pip install --no-build-isolation -e .`",
    "torch": "install torch (`pip install torch`)",
}


def backend_names() -> tuple[str, ...]:
    """Registered backend names, the default (``"native"``) first."""
    return tuple(_REGISTRY)


def register_backend(name: str, factory: str | Callable[[BackendSetup], Backend]) -> None:
    """Register ``factory`` (``setup -> Backend`` or a ``"module:attribute"`` string) as ``name``."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"name: expected a non-empty string, got {name!r}")
    if name in _REGISTRY:
        raise ValueError(f"backend {name!r} is already registered")
    _REGISTRY[name] = factory


def _resolve(name: str) -> Callable[[BackendSetup], Backend]:
    entry = _REGISTRY[name]
    if not isinstance(entry, str):
        return entry
    module, attr = entry.split(":")
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        others = " or ".join(f"backend={n!r}" for n in _REGISTRY if n != name)
        hint = _INSTALL_HINT.get(name, f"make {module} importable")
        raise ValueError(f"backend {name!r} is unavailable ({exc}); {hint} or pass {others}") from exc
    return getattr(mod, attr)


def check_backend(name: object) -> str:
    """``name`` if it is a registered backend, else ``ValueError`` listing the valid names."""
    if not isinstance(name, str):
        raise TypeError(f"backend: expected a backend name (str), got {type(name).__name__}")
    return check_choice("backend", name, list(_REGISTRY))


def make_backend(name: str, setup: BackendSetup) -> Backend:
    """The backend ``name`` built for ``setup`` (``ValueError`` for unknown or unavailable names)."""
    return _resolve(check_backend(name))(setup)
