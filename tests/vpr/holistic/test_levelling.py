"""Tilt compensation (:mod:`vpr.holistic.levelling`): a view of a known world pattern taken by a
tilted camera, levelled with the camera's up vector, matches the upright view of the pattern."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vpr.data.formats import get_format
from vpr.holistic.levelling import Leveller, tilt_rotation


def _pattern(d: np.ndarray) -> np.ndarray:
    """A smooth grey value in [0, 1] of world directions ``d`` (``[..., 3]`` unit vectors)."""
    az = np.arctan2(d[..., 1], d[..., 0])
    el = np.arcsin(np.clip(d[..., 2], -1.0, 1.0))
    return 0.5 + 0.25 * np.sin(3.0 * az) * np.cos(2.0 * el) + 0.2 * np.sin(4.0 * el + az)


def _view(fmt_name: str, body_to_world: np.ndarray) -> np.ndarray:
    """float32 panorama of :func:`_pattern` seen by a camera with that rotation."""
    fmt = get_format(fmt_name)
    e, a = np.meshgrid(fmt.elevations, fmt.azimuths, indexing="ij")
    d = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)
    return _pattern(d @ body_to_world.T).astype(np.float32)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


@pytest.mark.parametrize(("axis", "deg"), [((1, 0, 0), 3.0), ((0.3, -1, 0), 2.5), ((-1, -1, 0), 8.0)])
def test_levelled_view_matches_the_upright_view(axis, deg):
    tilt = _rot(np.array(axis, float), math.radians(deg))  # body -> world, about a horizontal axis
    upright, tilted = _view("pano288", np.eye(3)), _view("pano288", tilt)
    up = tilt.T @ [0.0, 0.0, 1.0]  # world up in the camera frame: what the accelerometer reads
    levelled = Leveller("pano288").level(tilted, up)
    assert levelled.shape == tilted.shape and levelled.dtype == np.float32
    inner = slice(2, -3)  # rows whose source lies inside the format (no clamped border)
    err = np.abs(levelled - upright)[inner].mean()
    before = np.abs(tilted - upright)[inner].mean()
    assert err < 0.1 * before, (err, before)
    assert err < 3e-3


def test_levelling_keeps_the_yaw_and_level_views():
    lev = Leveller("pano288")
    img = (np.arange(48 * 288) % 251).astype(np.uint8).reshape(48, 288)
    np.testing.assert_array_equal(lev.level(img, (0.0, 0.0, 2.0)), img)
    # the smallest rotation adds no yaw: +z goes to up, and the horizontal axis it turns about stays
    q = tilt_rotation((0.05, 0.0, 1.0))
    np.testing.assert_allclose(q @ [0, 0, 1], np.array([0.05, 0, 1]) / math.hypot(0.05, 1), atol=1e-12)
    np.testing.assert_allclose(q @ [0, 1, 0], [0, 1, 0], atol=1e-12)


def test_levelling_rejects_bad_input():
    lev = Leveller("pano288")
    img = np.zeros((48, 288), np.uint8)
    with pytest.raises(ValueError, match="up"):
        lev.level(img, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="at most 30 deg"):
        lev.level(img, (1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="pano288 panorama of 48 x 288"):
        lev.level(np.zeros((40, 288), np.uint8), (0.0, 0.01, 1.0))
    with pytest.raises(ValueError, match="three finite numbers"):
        lev.level(img, (0.0, math.nan, 1.0))
    with pytest.raises(ValueError, match="three finite numbers"):  # upright but not finite
        lev.level(img, (0.0, 0.0, math.inf))
