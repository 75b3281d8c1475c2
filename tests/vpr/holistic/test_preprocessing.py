"""Tests of vpr.holistic.preprocessing and vpr.checks: edge filter, conversions, equalisation, validation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from vpr.checks import check_choice, check_divisible, check_panorama, check_panorama_batch
from vpr.data.formats import get_format
from vpr.holistic.preprocessing import (
    Preprocessing,
    average_pool,
    box_filter,
    edge_filter,
    equalize_hist,
    sobel,
    to_float,
    to_uint8,
)


def test_edge_filter_is_row_below_minus_row():
    img = np.array([[0, 10], [30, 5], [60, 5]], dtype=np.uint8)
    out = edge_filter(img)
    assert out.shape == (2, 2, 1) and out.dtype == np.float32
    np.testing.assert_allclose(out[:, :, 0] * 255, [[30, -5], [30, 0]], atol=1e-4)


def test_edge_filter_colour_and_float():
    img = np.random.default_rng(0).random((5, 7, 3)).astype(np.float32)
    out = edge_filter(img)
    assert out.shape == (4, 7, 3)
    np.testing.assert_allclose(out, img[1:] - img[:-1], atol=1e-7)


@given(arrays(np.uint8, (6, 8)))
@settings(max_examples=30, deadline=None)
def test_edge_filter_range(img):
    out = edge_filter(img)
    assert np.all(np.abs(out) <= 1.0 + 1e-6)


def test_to_float_to_uint8_roundtrip():
    img = np.arange(256, dtype=np.uint8).reshape(16, 16)
    f = to_float(img)
    assert f.dtype == np.float32 and f.min() == 0.0 and f.max() == 1.0
    np.testing.assert_array_equal(to_uint8(f), img)


def test_equalize_sobel_box_shapes():
    img = np.random.default_rng(1).integers(0, 256, (48, 288), dtype=np.uint8)
    eq = equalize_hist(img)
    assert eq.dtype == np.uint8 and eq.shape == img.shape
    eqf = equalize_hist(to_float(img))
    assert eqf.dtype == np.float32 and eqf.shape == img.shape
    assert sobel(img).shape == img.shape
    col = np.random.default_rng(1).random((10, 12, 3)).astype(np.float32)
    assert sobel(col).shape == col.shape
    box = box_filter(img, 7)
    assert box.shape == img.shape and box.dtype == np.float32
    # wraps in azimuth: a constant image stays constant, a rolled image gives a rolled result
    np.testing.assert_allclose(box_filter(np.roll(img, 5, axis=1), 7), np.roll(box, 5, axis=1), atol=1e-6)


def test_preprocessing_dataclass_and_elevations():
    fmt = get_format("pano288")
    prep = Preprocessing()
    out = prep(np.zeros(fmt.shape, np.uint8))
    assert out.shape == (47, 288, 1) and out.dtype == np.float32
    np.testing.assert_allclose(prep.output_elevations(fmt.elevations), fmt.edge_filtered().elevations)
    raw = Preprocessing(edge_filter=False)
    assert raw(np.zeros(fmt.shape, np.uint8)).shape == (48, 288, 1)
    batch = np.random.default_rng(2).integers(0, 256, (3,) + fmt.shape, dtype=np.uint8)
    np.testing.assert_allclose(prep.batch(batch), np.stack([prep(b) for b in batch]))
    eq = Preprocessing(equalize=True, prefilter=3)
    np.testing.assert_allclose(eq.batch(batch), np.stack([eq(b) for b in batch]))
    with pytest.raises(ValueError, match="prefilter"):
        Preprocessing(prefilter=4)


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (np.zeros((48,), np.uint8), "shape"),
        (np.zeros((48, 288, 1, 1), np.uint8), "shape"),
        (np.zeros((48, 288), np.float64), "dtype"),
        (np.zeros((48, 288), np.int32), "dtype"),
        (np.full((48, 288), np.nan, np.float32), "NaN"),
    ],
)
def test_check_panorama_rejects(value, match):
    with pytest.raises(ValueError, match=match) as err:
        check_panorama("snapshot", value)
    assert "argument 'snapshot'" in str(err.value)


def test_check_panorama_type_and_sizes():
    with pytest.raises(TypeError, match="numpy array"):
        check_panorama("x", "not an image")
    with pytest.raises(ValueError, match="288"):
        check_panorama("x", np.zeros((48, 287), np.uint8), height=48, width=288)
    with pytest.raises(ValueError, match="channel"):
        check_panorama("x", np.zeros((48, 288, 3), np.uint8), channels=1)
    like = np.zeros((4, 6), np.uint8)
    assert check_panorama_batch("maps", [like, like], like=like).shape == (2, 4, 6)
    with pytest.raises(ValueError, match=r"\[N, 4, 6\]"):
        check_panorama_batch("maps", np.zeros((2, 4, 5), np.uint8), like=like)
    with pytest.raises(ValueError, match="multiple"):
        check_divisible("width", 288, "n_alpha", 100)
    with pytest.raises(ValueError, match="expected one of"):
        check_choice("backend", "gpu", ("native", "torch"))


@given(st.integers(2, 6), st.integers(2, 9), st.integers(1, 3))
@settings(max_examples=20, deadline=None)
def test_edge_filter_shapes_property(h, w, c):
    img = np.zeros((h, w, c), np.uint8)
    assert edge_filter(img).shape == (h - 1, w, c)


def test_edge_clip_saturates_edges_and_is_validated():
    from vpr.holistic.preprocessing import FLEER_EDGE_CLIP, Preprocessing

    img = np.zeros((10, 8), np.uint8)
    img[5:] = 200  # one strong edge (200/255) and nothing else
    out = Preprocessing(edge_clip=FLEER_EDGE_CLIP)(img)
    assert out.max() == pytest.approx(FLEER_EDGE_CLIP) and out.min() == 0.0
    assert FLEER_EDGE_CLIP == pytest.approx(127 / 2310.72)
    batch = Preprocessing(edge_clip=0.1).batch(np.stack([img, img]))
    assert np.allclose(batch[0], Preprocessing(edge_clip=0.1)(img))
    for bad in (0, -0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="edge_clip"):
            Preprocessing(edge_clip=bad)
    with pytest.raises(ValueError, match="edge_filter"):
        Preprocessing(edge_filter=False, edge_clip=0.1)


def _pool_case(f: int):
    side = st.integers(1, 4).map(lambda k: k * f)
    shape = st.tuples(st.integers(1, 2), side, side, st.sampled_from([1, 3]))
    return st.tuples(st.just(f), arrays(np.uint8, shape))


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 3).flatmap(_pool_case))
def test_average_pool_equals_torch_avg_pool(case):
    import torch
    import torch.nn.functional as F

    f, img = case
    ref = F.avg_pool2d(torch.from_numpy(img).permute(0, 3, 1, 2).double() / 255.0, f).permute(0, 2, 3, 1)
    out = average_pool(img, f)
    assert out.dtype == np.float32 and out.shape == ref.shape
    np.testing.assert_allclose(out, ref.numpy(), atol=1e-6)
    np.testing.assert_array_equal(average_pool(img[0], f), out[0])  # no batch axis


def test_average_pool_rejects_bad_factor_and_shape():
    img = np.zeros((4, 6, 3), np.uint8)
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="factor must be a positive integer"):
            average_pool(img, bad)
    with pytest.raises(ValueError, match="factor 4 must divide the image size 4 x 6"):
        average_pool(img, 4)
    with pytest.raises(ValueError, match=r"expected images \[..., h, w, c\]"):
        average_pool(img[:, :, 0], 2)
