"""The unfolding prefilter: camera-pixel footprints, exact box averages, filtering after the camera."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.camera import EquidistantFisheye
from sim.camera.photometric import photometric_preset
from sim.camera.prefilter import FootprintPrefilter, footprint_widths
from vpr.data.formats import get_format

CAM = EquidistantFisheye()
PANO = get_format("pano288")


def test_footprint_of_the_default_camera_widens_towards_the_zenith():
    h_az, h_el = footprint_widths(PANO, CAM)
    assert h_az.shape == h_el.shape == (48,)
    # equidistant 480 px / 185 deg: 148.6 px per radian; 3.5 px at the horizon row (rho = 233 px)
    f = 240.0 / np.deg2rad(92.5)
    assert h_az[-1] == pytest.approx(3.5 / (f * np.pi / 2) / (2 * np.pi / 288), rel=1e-3)
    assert h_el[24] == pytest.approx(3.5 / f / np.deg2rad(75 / 47), rel=1e-3)
    assert np.all(np.diff(h_az) < 0)  # row 0 is the highest elevation: the widest box
    assert np.allclose(h_el, h_el[0])  # equidistant rows: one radial width


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_constant_images_stay_constant_and_the_mean_is_kept(seed):
    p = FootprintPrefilter(PANO, CAM)
    rng = np.random.default_rng(seed)
    v = int(rng.integers(0, 256))
    assert (p(np.full((48, 288), v, np.uint8)) == v).all()
    img = rng.random((48, 288)).astype(np.float32)
    out = p(img)
    assert out.dtype == np.float32 and out.shape == img.shape
    # azimuth wraps: every row keeps its mean exactly under the horizontal pass (the vertical pass
    # repeats the end rows, so compare the column-summed means only in the interior)
    assert abs(float(out.mean()) - float(img.mean())) < 2e-3


def test_box_of_integer_width_is_the_plain_box_average():
    from sim.camera import prefilter as mod

    row = np.random.default_rng(1).random(288)
    got = mod._box_weights(288, np.full(288, 1.5), wrap=True) @ row  # a 3-column box, wrapping
    assert np.allclose(got, (np.roll(row, 1) + row + np.roll(row, -1)) / 3)
    # fractional widths put the remainder on the outermost pixels
    w = mod._box_weights(10, np.full(10, 1.0), wrap=False).toarray()
    assert np.allclose(w[5, 4:7], [0.25, 0.5, 0.25]) and np.allclose(w.sum(1), 1.0)


def test_the_filter_rejects_an_image_of_another_format():
    p = FootprintPrefilter(PANO, CAM)
    with pytest.raises(ValueError, match=r"\[48, 288"):
        p(np.zeros((64, 384), np.uint8))
    with pytest.raises(ValueError, match="prefilter size"):
        FootprintPrefilter(PANO, CAM, size=0)


def test_a_saturated_lamp_does_not_bleed_when_the_camera_clips_first():
    """A thin line 200x brighter than the room: filtering the camera's 8-bit frame keeps the
    saturated area to the line itself, a blur of linear radiance spreads it over the box."""
    from sim.render.radiance import PhotometricCapture

    rad = np.full((48, 288), 0.05, np.float32)
    rad[20, :] = 10.0
    params = photometric_preset("ideal")

    class _Filter:  # the renderer's role in PhotometricCapture: its prefilter method
        def __init__(self) -> None:
            self.p = FootprintPrefilter(PANO, CAM)

        def prefilter(self, img, fmt):
            return self.p(img)

    filtering = PhotometricCapture(params, fisheye=CAM, prefilter=True, renderer=_Filter())
    cam_first = filtering.frame(rad, "pano288", 0)
    blurred = FootprintPrefilter(PANO, CAM)(rad)
    blur_first = PhotometricCapture(params, fisheye=CAM).frame(blurred, "pano288", 0)
    assert (blur_first >= 254).sum() > 2 * (cam_first >= 254).sum()
    with pytest.raises(ValueError, match="needs the renderer"):
        PhotometricCapture(params, fisheye=CAM, prefilter=True)
