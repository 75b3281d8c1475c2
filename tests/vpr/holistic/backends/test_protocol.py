"""The backend protocol (vpr.holistic.backends.base) and its registry, on every registered backend."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vpr.holistic.backends import backend_names, make_backend, register_backend
from vpr.holistic.backends.base import Backend, BackendSetup, BatchResult, SearchResult, Stack
from vpr.holistic.scale_planes import compass_scales, minwarping_scales
from vpr.holistic.template import build_template

H, W, N = 9, 24, 12


def _setup(template: bool = True, channels: int = 1) -> BackendSetup:
    elev = np.deg2rad(np.linspace(70.0, -5.0, H))
    if not template:
        return BackendSetup(elev, W, channels, compass_scales())
    scales = minwarping_scales()
    return BackendSetup(elev, W, channels, scales, "nsad", build_template(W, scales), N, N)


def _images(seed: int, n: int, channels: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    base = rng.standard_normal((H, W, channels)).astype(np.float32)
    out = [np.roll(base, 3 * k, axis=1) + 0.2 * rng.standard_normal(base.shape) for k in range(n)]
    return np.stack(out).astype(np.float32)


def test_registry_lists_the_three_backends_and_rejects_unknown_names():
    assert backend_names() == ("native", "torch", "numpy")
    with pytest.raises(ValueError, match=r"backend 'cuda'; expected one of \['native', 'torch', 'numpy'\]"):
        make_backend("cuda", _setup())
    with pytest.raises(TypeError, match="backend"):
        make_backend(3, _setup())
    with pytest.raises(ValueError, match="already registered"):
        register_backend("numpy", "vpr.holistic.backends.numpy_backend:NumpyBackend")


@pytest.mark.parametrize("name", backend_names())
def test_every_backend_implements_the_protocol_with_typed_results(name):
    backend = make_backend(name, _setup())
    assert isinstance(backend, Backend) and backend.name == name
    s, c = _images(0, 2)
    st = backend.stack(s, c)
    assert isinstance(st, Stack)
    r = st.search(None, True)
    assert isinstance(r, SearchResult) and dataclasses.is_dataclass(r)
    assert isinstance(r.alpha_col, int) and isinstance(r.psi_col, int) and isinstance(r.score, float)
    assert 0 <= r.alpha_col < W and 0 <= r.psi_col < W and r.distance == pytest.approx(r.score / W)
    assert r.grid.shape == (N, N) and r.grid.dtype == np.float64
    assert r.grid[r.alpha_col * N // W, r.psi_col * N // W] == pytest.approx(r.score)
    assert st.search().grid is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.score = 0.0  # type: ignore[misc]
    sums = st.compass_sums()
    assert sums.shape == (W,) and sums.dtype == np.float64
    sc = st.scores(np.array([[r.alpha_col, r.psi_col], [r.alpha_col + W, r.psi_col - W]]))
    assert sc.dtype == np.float64 and sc == pytest.approx([r.score, r.score], abs=1e-4)
    b = backend.search_batch(s, _images(1, 3), True, None, 1)
    assert isinstance(b, BatchResult) and b.alpha_col.dtype == np.int64 and b.distance.shape == (3,)
    cb = backend.compass_batch(s, _images(1, 3), True, 1)
    assert cb.alpha_col is None and cb.psi_col.dtype == np.int64


@pytest.mark.parametrize("name", backend_names())
def test_several_stacks_alive_at_once_are_independent(name):
    """Stacks made one after the other keep their own planes (the native kernel held one before)."""
    backend = make_backend(name, _setup())
    imgs = _images(2, 4)
    stacks = [backend.stack(imgs[0], m) for m in imgs[1:]]  # all alive together
    alone = []
    for m in imgs[1:]:
        one = backend.stack(imgs[0], m)
        alone.append((one.search(None, True), one.compass_sums()))
        del one
    for st, (want, sums) in zip(stacks, alone, strict=True):
        got = st.search(None, True)
        assert (got.alpha_col, got.psi_col, got.score) == (want.alpha_col, want.psi_col, want.score)
        np.testing.assert_array_equal(got.grid, want.grid)
        np.testing.assert_array_equal(st.compass_sums(), sums)
    scores = [st.search().score for st in stacks]
    assert len(set(scores)) > 1  # different pairs, different results


def test_native_stacks_interleave_with_batches_and_outlive_their_kernel():
    backend = make_backend("native", _setup())
    imgs = _images(3, 5)
    st = backend.stack(imgs[0], imgs[1])
    before = st.search(None, True)
    backend.search_batch(imgs[0], imgs[1:], True, None, 2)  # uses the kernel's scratch buffers
    for m in imgs[2:]:
        backend.stack(m, imgs[0])
    after = st.search(None, True)
    np.testing.assert_array_equal(before.grid, after.grid)
    del backend
    assert st.search().score == before.score


@pytest.mark.parametrize("name", backend_names())
def test_compass_only_backend_has_no_search(name):
    backend = make_backend(name, _setup(template=False))
    s, c = _images(4, 2)
    st = backend.stack(s, c)
    assert st.compass_sums().shape == (W,)
    with pytest.raises(ValueError, match="search"):
        st.search()
    with pytest.raises(ValueError, match="search_batch"):
        backend.search_batch(s, c[None])


def test_backends_agree_through_the_protocol():
    """Same inputs, three backends: numpy == torch (float) and native within its quantisation."""
    s, c = _images(5, 2, channels=3)
    res = {n: make_backend(n, _setup(channels=3)).stack(s, c) for n in backend_names()}
    ref = res["numpy"].search(None, True)
    tor = res["torch"].search(None, True)
    nat = res["native"].search(None, True)
    assert (tor.alpha_col, tor.psi_col) == (ref.alpha_col, ref.psi_col)
    np.testing.assert_allclose(tor.grid, ref.grid, rtol=1e-4)
    np.testing.assert_allclose(res["torch"].compass_sums(), res["numpy"].compass_sums(), rtol=1e-4)
    np.testing.assert_allclose(nat.grid, ref.grid, atol=0.03 * W)  # 8-bit planes, mean over channels
    np.testing.assert_allclose(res["native"].planes(), res["numpy"].planes(), atol=0.06)


@pytest.mark.parametrize("name", backend_names())
def test_protocol_input_errors_name_the_argument(name):
    backend = make_backend(name, _setup())
    s, c = _images(6, 2)
    with pytest.raises(ValueError, match="current.*float32"):
        backend.stack(s, c.astype(np.float64))
    st = backend.stack(s, c)
    with pytest.raises(ValueError, match="keep_psi"):
        st.search(N + 1)
    with pytest.raises(ValueError, match="pairs"):
        st.scores(np.zeros((2, 3), np.int64))
    with pytest.raises(ValueError, match="maps"):
        backend.search_batch(s, s)
