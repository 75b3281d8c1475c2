"""HDR: Robertson fusion recovers monotone radiance; saturation fix; log tone mapping."""

from __future__ import annotations

import numpy as np
import pytest

from sim.render.hdr import (
    exposure_factors,
    fix_saturation,
    fuse_exposures,
    hdr_image,
    linear_response,
    tonemap_log,
)


def _series(radiance: np.ndarray, times: np.ndarray) -> list[np.ndarray]:
    return [np.clip(np.rint(radiance * t * 255.0), 0, 255).astype(np.uint8) for t in times]


def _scene(h: int = 16, w: int = 64) -> np.ndarray:
    """Radiance rising over 3.5 decades along the width, a bit of variation per channel."""
    ramp = np.logspace(-2.5, 1.0, w)[None, :, None] * np.ones((h, 1, 3))
    return ramp * np.array([1.0, 0.8, 0.6])


def test_exposure_factors_halve():
    f = exposure_factors(5)
    assert f.tolist() == [4.0, 2.0, 1.0, 0.5, 0.25]
    with pytest.raises(ValueError, match="n must be"):
        exposure_factors(1)


def test_fusion_recovers_monotone_radiance():
    rad = _scene()
    times = exposure_factors(5)
    fused = fuse_exposures(_series(rad, times), times)
    assert fused.shape == rad.shape and fused.dtype == np.float32 and np.all(np.isfinite(fused))
    for c in range(3):
        row = fused[0, :, c]
        assert np.all(np.diff(row) >= -1e-6 * row[1:]), "fused radiance must rise with true radiance"
    # Where some exposure is well exposed, fused radiance is proportional to the truth.
    mid = (rad * times.max() * 255 > 20) & (rad * times.min() * 255 < 235)
    ratio = fused[mid] / rad[mid]
    assert ratio.std() / ratio.mean() < 0.1


def test_saturation_fix():
    rad = _scene()
    times = exposure_factors(5)
    images = _series(rad, times)
    fused = fuse_exposures(images, times)
    sat = images[int(np.argmin(times))] >= 252  # saturated even in the shortest exposure
    assert sat.any()
    assert fused[sat].min() >= fused[~sat].max() - 1e-6  # brightest pixels stay brightest
    dark = images[int(np.argmax(times))] <= 3
    assert dark.any() and fused[dark].max() <= fused[~dark].min() + 1e-6
    # A radiance map with holes (NaN / zero) is repaired.
    broken = fused.copy()
    broken[0, -1] = np.nan
    broken[0, 0] = 0.0
    fixed = fix_saturation(broken, [cv for cv in images], times)
    assert np.all(np.isfinite(fixed)) and np.all(fixed > 0)


def test_tonemap_log_8_and_16_bit():
    rad = _scene()
    out8 = tonemap_log(rad, 8)
    out16 = tonemap_log(rad, 16)
    assert out8.dtype == np.uint8 and out16.dtype == np.uint16
    assert out8.min() == 0 and out8.max() == 255 and out16.max() == 65535
    # log mapping: equal radiance ratios -> equal steps
    steps = np.diff(out16[0, :, 0].astype(float))
    assert steps.std() < 2.0


def test_hdr_image_grey_and_real_series():
    rad = _scene()[..., 0]
    times = np.array([1 / 30, 1 / 60, 1 / 120, 1 / 240, 1 / 480]) * 30  # "real" exposure times
    images = _series(rad, times)
    out = hdr_image(images, times)
    assert out.shape == rad.shape and out.dtype == np.uint8
    assert np.all(np.diff(out[0].astype(int)) >= 0)
    assert hdr_image(images, times, response="calibrate").shape == rad.shape


def test_bad_input():
    img = np.zeros((4, 4), np.uint8)
    with pytest.raises(ValueError, match="times must hold 2"):
        fuse_exposures([img, img], [1.0])
    with pytest.raises(ValueError, match=r"images\[1\]"):
        fuse_exposures([img, np.zeros((4, 5), np.uint8)], [1.0, 0.5])
    with pytest.raises(ValueError, match="response must"):
        fuse_exposures([img, img], [1.0, 0.5], response="gamma")
    with pytest.raises(ValueError, match="bits must be 8 or 16"):
        tonemap_log(np.ones((2, 2)), 12)


def test_hdr_from_radiance_reproduces_radiance_ratios():
    from sim.camera.photometric import fusion_response, panorama_zenith, photometric_preset
    from sim.render.hdr import hdr_from_radiance, radiance_exposure_series
    from vpr.data.formats import get_format

    fmt_z = panorama_zenith(get_format("pano384"))
    levels = np.array([0.02, 0.1, 0.5, 2.0], np.float32)  # 6.6 stops
    rad = np.repeat(np.repeat(levels, 96)[None, :], 64, axis=0)
    rad = np.stack([rad, 0.8 * rad, 0.6 * rad], axis=-1)
    for name in ("ideal", "fleer"):
        p = photometric_preset(name).replace(exposure_mode="auto")
        images, times = radiance_exposure_series(rad, p, 5, 11, zenith=fmt_z)
        assert len(images) == 5 and all(im.dtype == np.uint8 for im in images)
        assert np.allclose(times[:-1] / times[1:], 2.0)
        again, _ = radiance_exposure_series(rad, p, 5, 11, zenith=fmt_z)
        assert all(np.array_equal(a, b) for a, b in zip(images, again, strict=True))
        fused = fuse_exposures(images, times, fusion_response(p))
        if name == "fleer":  # undo the model's vignetting (rows differ) to compare ratios
            from sim.camera.photometric import vignetting_factor

            fused = fused / vignetting_factor(fmt_z, p)[..., None]
        med = np.array([np.median(fused[:, 96 * k:96 * (k + 1), 1]) for k in range(4)])
        ratios, truth = med[1:] / med[:-1], levels[1:] / levels[:-1]
        assert np.allclose(ratios, truth, rtol=0.12), (name, ratios, truth)
        hdr = hdr_from_radiance(rad, p, 5, 11, zenith=fmt_z)
        assert hdr.dtype == np.uint16 and hdr.shape == rad.shape
        assert np.all(np.diff(np.median(hdr[..., 1], axis=0)[::96].astype(int)) > 0)


def test_bracket_range_and_fixed_bounds():
    from sim.render.hdr import bracket_range

    resp = linear_response()
    lo, hi = bracket_range([4.0, 1.0, 0.25], resp)
    assert lo == pytest.approx(resp[0].min() / 4.0) and hi == pytest.approx(resp[255].max() / 0.25)
    rad = _scene()
    inside = tonemap_log(np.clip(rad, 2 * lo, hi / 2), 16, (lo, hi))
    assert 0 < inside.min() and inside.max() < 65535  # a fixed range: the image does not fill it
    a = tonemap_log(rad, 16, (lo, hi))
    # a fixed range maps the same radiance to the same code whatever else is in the image
    b = tonemap_log(np.concatenate([rad, rad * 1e-3], axis=1), 16, (lo, hi))
    assert np.array_equal(a, b[:, : rad.shape[1]])
    wide = tonemap_log(np.concatenate([rad, rad * 1e-3], axis=1), 16)  # own min .. max: it moves
    assert not np.array_equal(tonemap_log(rad, 16), wide[:, : rad.shape[1]])
    with pytest.raises(ValueError, match="bounds must be 0 < E_min < E_max"):
        tonemap_log(rad, 8, (1.0, 0.5))
    with pytest.raises(ValueError, match="times must be positive"):
        bracket_range([1.0, 0.0], resp)
    images = _series(rad, np.array([4.0, 1.0, 0.25], np.float32))
    with pytest.raises(ValueError, match="tonemap must be one of bracket, image"):
        hdr_image(images, [4.0, 1.0, 0.25], tonemap="global")
    assert not np.array_equal(hdr_image(images, [4.0, 1.0, 0.25]),
                              hdr_image(images, [4.0, 1.0, 0.25], tonemap="image"))
