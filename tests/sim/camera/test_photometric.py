"""Photometric camera model: response, exposure, noise statistics, vignetting, bits, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.camera import EquidistantFisheye
from sim.camera.photometric import (
    Exposure,
    PhotometricParams,
    apply_response,
    expose,
    fisheye_zenith,
    invert_response,
    load_crf,
    panorama_pixel_area,
    panorama_zenith,
    photometric_from_dict,
    photometric_preset,
    photometric_preset_names,
    settle_exposure,
    vignetting_factor,
)
from vpr.data.formats import get_format

IDEAL = photometric_preset("ideal")


def _scene(h: int = 48, w: int = 288) -> np.ndarray:
    """Radiance over 2.5 decades, varying along the width; a brighter top."""
    ramp = np.logspace(-2.0, 0.5, w, dtype=np.float32)[None, :]
    return (ramp * np.linspace(1.5, 1.0, h, dtype=np.float32)[:, None]).astype(np.float32)


def test_presets_load_and_default_is_the_paper_001_camera():
    assert {"fleer", "offermann", "ideal"} <= set(photometric_preset_names())
    p = photometric_preset()
    assert p.exposure_mode == "auto" and p.meter_exclude_zenith_deg == 15.0 and p.bits == 8
    assert photometric_from_dict(None) == p
    assert photometric_from_dict({"preset": "fleer", "bits": 12}).bits == 12


@pytest.mark.parametrize("response", ["srgb", "gamma", "linear"])
def test_response_monotone_and_inverted(response):
    p = PhotometricParams(response=response, vignetting="none")
    v = np.linspace(0, 1, 1001, dtype=np.float32)
    y = apply_response(v, p)
    assert y[0] == 0 and abs(y[-1] - 1) < 1e-6 and np.all(np.diff(y) > 0)
    assert np.allclose(invert_response(y, p), v, atol=2e-5)


def test_measured_crf_table(tmp_path):
    # An OpenCV-style [256, 1, 3] inverse response: z -> exposure, here a gamma-2 camera.
    z = (np.arange(256) + 1.0) / 256.0
    table = np.repeat((z**2)[:, None, None], 3, axis=2).astype(np.float32)
    path = tmp_path / "crf.npy"
    np.save(path, table)
    p = PhotometricParams(response="crf", crf_file=str(path), vignetting="none")
    assert load_crf(path).shape == (256, 3)
    v = np.linspace(0.01, 1, 200, dtype=np.float32)
    y = apply_response(v, p)
    assert np.all(np.diff(y) > 0)
    assert np.allclose(y, np.clip(np.sqrt(v) - 1 / 256, 0, 1), atol=0.01)  # ~ the gamma-2 curve
    bad = tmp_path / "short.txt"
    np.savetxt(bad, np.arange(10.0))
    with pytest.raises(ValueError, match="256 entries"):
        apply_response(v, PhotometricParams(response="crf", crf_file=str(bad)))


def test_fixed_exposure_scales_linearly_and_saturates():
    p = IDEAL.replace(exposure_mode="fixed", response="linear", bits=12)
    rad = _scene()
    a = expose(rad, p, None, exposure=Exposure(0.5)).astype(np.float64)
    b = expose(rad, p, None, exposure=Exposure(1.0)).astype(np.float64)
    c = expose(rad * 0.5, p, None, exposure=Exposure(1.0))
    assert np.array_equal(a, c)  # only radiance * time matters
    ok = b < 4095
    assert np.allclose(b[ok], 2 * a[ok], atol=1.01)  # twice the exposure, twice the code
    assert (b == 4095).any() and np.all(b[rad >= 1.0] == 4095)  # clipped at full scale
    assert np.array_equal(expose(rad, p, None, exposure=Exposure(0.5, gain=2.0)), b.astype(np.uint16))


def test_auto_exposure_hits_target_and_respects_gain_limit():
    fmt = get_format("pano288")
    z = panorama_zenith(fmt)
    p = photometric_preset("fleer").replace(full_well=0.0, read_noise=0.0)
    rad = _scene()
    e = settle_exposure(rad, p, z)
    img = expose(rad, p, None, zenith=z)
    assert abs(img.mean() / 255.0 - p.target_mean) < 0.01
    # Ten times the light: one tenth of the exposure, the same image.
    e10 = settle_exposure(rad * 10, p, z)
    assert e10.total == pytest.approx(e.total / 10, rel=1e-3)
    # A very dark scene: time at its limit, gain at its limit, and darker than the target.
    dark = p.replace(exposure_max=e.time / 100)
    ed = settle_exposure(rad, dark, z)
    assert ed.time == dark.exposure_max and ed.gain == dark.gain_max
    assert expose(rad, dark, None, zenith=z).mean() / 255.0 < p.target_mean - 0.1
    # Metering leaves out the top 15 deg: a lamp there does not change the exposure.
    full = get_format("pano384full")
    zf = panorama_zenith(full)
    lamp = np.ones((full.height, full.width), np.float32)
    lamp2 = lamp.copy()
    lamp2[zf[:, 0] < np.deg2rad(10)] = 1000.0
    assert settle_exposure(lamp2, p, zf) == settle_exposure(lamp, p, zf)


def test_noise_is_deterministic_and_matches_the_model():
    p = PhotometricParams(exposure_mode="fixed", response="linear", vignetting="none", bits=12,
                          full_well=2000.0, read_noise=10.0)
    rad = np.full((200, 200), 0.25, np.float32)
    e = Exposure(1.0, gain=2.0)
    a, b = expose(rad, p, 7, exposure=e), expose(rad, p, 7, exposure=e)
    assert a.dtype == np.uint16 and np.array_equal(a, b)
    assert not np.array_equal(a, expose(rad, p, 8, exposure=e))
    level = a.astype(np.float64) / 4095.0
    electrons = 0.25 * 2000.0
    mean, var = 0.25 * 2.0, (electrons + 10.0**2) * (2.0 / 2000.0) ** 2
    assert level.mean() == pytest.approx(mean, abs=4 * np.sqrt(var / level.size) + 1e-3)
    assert level.var() == pytest.approx(var + 1 / (12 * 4095.0**2), rel=0.05)
    assert np.array_equal(expose(rad, p, None, exposure=e), expose(rad, p.replace(
        full_well=0.0, read_noise=0.0), 7, exposure=e))  # rng None = noise-free


def test_dark_pixels_have_poisson_shot_noise():
    p = PhotometricParams(exposure_mode="fixed", response="linear", vignetting="none", bits=12,
                          full_well=2000.0, read_noise=0.0)
    rad = np.full((300, 300), 0.01, np.float32)  # 20 electrons: the exact Poisson branch
    level = expose(rad, p, 3, exposure=Exposure(1.0)).astype(np.float64) / 4095.0
    electrons = np.rint(level * 2000.0)
    assert electrons.mean() == pytest.approx(20.0, abs=0.1)
    assert electrons.var() == pytest.approx(20.0, rel=0.05)
    skew = ((electrons - 20.0) ** 3).mean() / 20.0**1.5
    assert skew == pytest.approx(1 / np.sqrt(20.0), abs=0.04)  # Poisson's skew (a Gaussian has 0)
    counts = np.bincount(electrons.astype(int).ravel(), minlength=40)[:40] / electrons.size
    k = np.arange(40)
    from math import lgamma

    pmf = np.exp(k * np.log(20.0) - 20.0 - np.array([lgamma(i + 1) for i in k]))
    assert np.abs(counts - pmf).max() < 0.01


def test_pixel_area_matches_the_fisheye_and_divides_the_noise():
    cam = EquidistantFisheye(size=(480, 480), fov_deg=185.0)
    fmt = get_format("pano288")
    area = panorama_pixel_area(fmt, cam)[:, 0]
    f = 240.0 / np.deg2rad(92.5)  # equidistant: r = f theta, footprint f^2 theta dtheta dphi
    theta = np.pi / 2 - fmt.elevations
    expected = f**2 * theta * np.deg2rad(75.0 / 47) * (2 * np.pi / 288)
    assert np.allclose(area, expected, rtol=0.01)
    assert np.allclose(panorama_pixel_area(fmt, cam, prefilter=True)[:, 0], 49 * area, rtol=1e-6)
    p = PhotometricParams(exposure_mode="fixed", response="linear", vignetting="none", bits=12,
                          full_well=1000.0, read_noise=5.0)
    rad = np.full((100, 100), 0.5, np.float32)
    one = expose(rad, p, 1, exposure=Exposure(1.0)).astype(np.float64) / 4095
    many = expose(rad, p, 1, exposure=Exposure(1.0), pixel_area=25.0).astype(np.float64) / 4095
    assert many.mean() == pytest.approx(one.mean(), abs=2e-3)
    assert many.var() == pytest.approx(one.var() / 25, rel=0.15)


def test_vignetting_one_on_axis_symmetric_and_falling():
    for p in (photometric_preset("fleer"), PhotometricParams(vignetting="cos4")):
        theta = np.linspace(0, np.pi / 2, 50)
        v = vignetting_factor(theta, p)
        assert v[0] == 1.0 and np.all(np.diff(v) <= 0) and v[-1] < 1.0
        assert np.array_equal(vignetting_factor(-theta, p), v)
    cam = EquidistantFisheye(size=(101, 101), fov_deg=185.0)
    z = fisheye_zenith(cam)
    v = vignetting_factor(z, photometric_preset("fleer"))
    assert v[50, 50] == pytest.approx(1.0, abs=1e-6)
    assert np.allclose(v, v[::-1, :], atol=1e-5) and np.allclose(v, v.T, atol=1e-5)
    assert v[0, 0] == 0.0  # outside the image circle
    pano = expose(np.ones((48, 288), np.float32), photometric_preset("fleer").replace(
        exposure_mode="fixed", exposure=0.5, full_well=0.0, read_noise=0.0), None,
        zenith=panorama_zenith(get_format("pano288")))
    assert np.all(pano == pano[:, :1]) and np.all(np.diff(pano[:, 0].astype(int)) <= 0)


def test_output_bits_and_colour():
    rad = np.stack([_scene()] * 3, axis=-1)
    for bits, dtype, top in ((8, np.uint8, 255), (12, np.uint16, 4095)):
        p = photometric_preset("fleer").replace(bits=bits)
        img = expose(rad * 100, p, 3, zenith=panorama_zenith(get_format("pano288")),
                     exposure=Exposure(1.0, 4.0))
        assert img.dtype == dtype and img.shape == rad.shape and img.max() == top


@pytest.mark.parametrize("key, value, match", [
    ("exposure_mode", "manual", "exposure_mode must be one of"),
    ("gain_max", 0.5, "gain_max"),
    ("target_mean", 1.0, "target_mean"),
    ("bits", 10, "bits must be 8 or 12"),
    ("vignetting", "cos3", "vignetting must be one of"),
    ("full_well", -1.0, "full_well"),
    ("read_noise", float("nan"), "read_noise"),
    ("response", "crf", "crf_file"),
    ("exposure", True, "exposure"),
])
def test_invalid_params_rejected(key, value, match):
    with pytest.raises(ValueError, match=match):
        PhotometricParams(**{key: value})
    with pytest.raises(ValueError, match=f"spec.yaml: photometric: {match}"):
        photometric_from_dict({key: value}, source="spec.yaml: photometric")


def test_bad_config_and_inputs_rejected():
    with pytest.raises(ValueError, match="unknown key 'gian'"):
        photometric_from_dict({"gian": 2})
    with pytest.raises(ValueError, match="unknown photometric preset 'nope'.*fleer"):
        photometric_from_dict("nope")
    p = photometric_preset()
    with pytest.raises(ValueError, match="zenith .* is required"):
        expose(np.ones((4, 4), np.float32), p, 0)
    with pytest.raises(TypeError, match="float array"):
        expose(np.ones((4, 4), np.uint8), IDEAL, 0)
    with pytest.raises(ValueError, match="finite and >= 0"):
        expose(-np.ones((4, 4), np.float32), IDEAL, 0)
    with pytest.raises(ValueError, match="'variant' needs"):
        expose(np.ones((4, 4), np.float32), IDEAL.replace(exposure_mode="variant"), 0)
    with pytest.raises(ValueError, match="does not broadcast"):
        expose(np.ones((4, 4), np.float32), p, 0, zenith=np.zeros((3, 1)))


def _settle_one_step_at_a_time(radiance, p, zenith):
    """settle_exposure's bisection as its docstring states it, one exposure per evaluation."""
    v = vignetting_factor(zenith, p) if p.vignetting != "none" else np.float32(1.0)
    lum = np.broadcast_to(radiance * v, radiance.shape)
    keep = ~(np.broadcast_to(zenith, lum.shape) < np.float32(np.deg2rad(p.meter_exclude_zenith_deg)))
    sample = lum[keep]
    sample = sample[:: max(1, sample.size // 1024)].astype(np.float64)

    def level(log_k):
        return float(apply_response(np.minimum(sample * math.exp(log_k), 1.0), p).mean())

    k0 = float(invert_response(np.float32(p.target_mean), p)) / float(sample.mean())
    lo, hi = math.log(k0) - 1.0, math.log(k0) + 6.0
    while level(lo) > p.target_mean and lo > math.log(k0) - 40:
        lo -= 6.0
    while level(hi) < p.target_mean and hi < math.log(k0) + 40:
        hi += 6.0
    for _ in range(16):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if level(mid) < p.target_mean else (lo, mid)
    k = math.exp(0.5 * (lo + hi))
    t = min(max(k, p.exposure_min), p.exposure_max)
    return Exposure(t, min(max(k / t, 1.0), p.gain_max))


@pytest.mark.parametrize("response", ["srgb", "gamma", "linear"])
def test_auto_exposure_equals_the_one_step_bisection(response):
    """The batched bisection (several midpoints per evaluation) takes exactly the steps of the
    plain one-at-a-time bisection, on scenes from dark (gain limit) to bright."""
    p = PhotometricParams(response=response, gain_max=4.0, exposure_max=50.0)
    z = panorama_zenith(get_format("pano288"))
    rng = np.random.default_rng(5)
    for scale in (1e-4, 0.03, 1.0, 40.0):
        rad = (_scene() * rng.uniform(0.5, 2.0, (48, 288)) * scale).astype(np.float32)
        assert settle_exposure(rad, p, z) == _settle_one_step_at_a_time(rad, p, z)


def test_frame_is_the_model_step_by_step():
    """expose = round(response(clip(gain * (lam + sqrt(lam + r^2) n) / well)) * 255) with
    lam = min(L V t well, 4 well) and n the seeded generator's standard normals."""
    p = photometric_preset("fleer")
    f = get_format("pano288")
    z, area = panorama_zenith(f), panorama_pixel_area(f, EquidistantFisheye())
    rad = (_scene() * 3.0).astype(np.float32)
    e = settle_exposure(rad, p, z)
    well = p.full_well * np.maximum(area.astype(np.float64), 1.0)
    lam = np.minimum((rad * vignetting_factor(z, p) * np.float32(e.time)).astype(np.float64) * well, 4 * well)
    read = p.read_noise * np.sqrt(np.maximum(area.astype(np.float64), 1.0))
    n = np.random.default_rng(9).standard_normal(lam.shape)
    assert lam.min() > 64  # all pixels take the normal approximation
    level = np.clip((lam + np.sqrt(lam + read * read) * n) * (e.gain / well), 0, 1).astype(np.float32)
    want = np.rint(apply_response(level, p) * np.float32(255)).astype(np.uint8)
    np.testing.assert_array_equal(expose(rad, p, 9, zenith=z, pixel_area=area), want)
