"""Camera models: round trips, equidistant law, OCamCalib loader, camera YAML files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.camera import EquidistantFisheye, OCamModel, camera_names, load_camera, load_ocam_calib
from sim.camera.config import CAMERA_DIR
from sim.camera.ocam import write_ocam_calib

EXAMPLE = CAMERA_DIR / "ocam_example_calib_results.txt"


def _dir(theta: float, phi: float) -> np.ndarray:
    return np.array([[np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)]])


@settings(max_examples=200, deadline=None)
@given(theta=st.floats(0.0, np.deg2rad(92.5)), phi=st.floats(-np.pi, np.pi),
       fov=st.floats(120.0, 220.0), w=st.integers(64, 1000), h=st.integers(64, 1000))
def test_equidistant_round_trip(theta, phi, fov, w, h):
    cam = EquidistantFisheye(size=(w, h), fov_deg=fov)
    d = _dir(theta, phi)
    back = cam.unproject(cam.project(d))
    assert np.allclose(back, d, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(u=st.floats(0, 479), v=st.floats(0, 479))
def test_equidistant_pixel_round_trip(u, v):
    cam = EquidistantFisheye()
    px = np.array([[u, v]])
    assert np.allclose(cam.project(cam.unproject(px)), px, atol=1e-7)


def test_equidistant_radius_is_f_theta():
    cam = EquidistantFisheye(size=(480, 480), fov_deg=185.0)
    theta = np.deg2rad(np.linspace(0, 92.5, 20))
    px = cam.project(np.concatenate([_dir(t, 0.7) for t in theta]))
    r = np.hypot(px[:, 0] - cam.cx, px[:, 1] - cam.cy)
    assert np.allclose(r, cam.f * theta)
    assert r[-1] == pytest.approx(240.0)  # image circle of 185 deg fills the 480 px image
    assert cam.in_fov(_dir(np.deg2rad(92.0), 0))[0] and not cam.in_fov(_dir(np.deg2rad(93.0), 0))[0]


def test_image_orientation():
    """Forward (+x) at the top of the image, left (+y) on the right, zenith at the centre."""
    cam = EquidistantFisheye()
    fwd, left, up = cam.project(np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]))
    assert fwd[1] < cam.cy and fwd[0] == pytest.approx(cam.cx)
    assert left[0] > cam.cx and left[1] == pytest.approx(cam.cy)
    assert np.allclose(up, [cam.cx, cam.cy])


def test_bad_arguments():
    with pytest.raises(ValueError, match="fov_deg"):
        EquidistantFisheye(fov_deg=0)
    with pytest.raises(ValueError, match="size"):
        EquidistantFisheye(size=(1, 10))
    with pytest.raises(ValueError, match=r"directions must have shape \[N, 3\]"):
        EquidistantFisheye().project(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"pixels must have shape \[N, 2\]"):
        EquidistantFisheye().unproject(np.zeros(3))


def test_ocam_loads_example():
    cam = load_ocam_calib(EXAMPLE)
    assert isinstance(cam, OCamModel)
    assert cam.size == (640, 480)
    assert (cam.xc, cam.yc) == pytest.approx((241.3, 318.7))
    assert len(cam.ss) == 5 and len(cam.invpol) == 15 and cam.ss[0] < 0
    assert 170 < cam.fov_deg < 185
    centre = cam.project(np.array([[0.0, 0.0, 1.0]]))[0]
    assert centre == pytest.approx([cam.yc, cam.xc])  # (u, v) = (column, row)


@settings(max_examples=200, deadline=None)
@given(u=st.floats(0, 639), v=st.floats(0, 479))
def test_ocam_round_trip(u, v):
    cam = load_ocam_calib(EXAMPLE)
    px = np.array([[u, v]])
    d = cam.unproject(px)
    assert np.linalg.norm(d) == pytest.approx(1.0)
    assert np.allclose(cam.project(d), px, atol=0.05)  # invpol is a fit of ss's inverse


def test_ocam_orientation_matches_equidistant():
    cam = load_ocam_calib(EXAMPLE)
    fwd, left = cam.project(np.array([[1.0, 0, 0.3], [0, 1.0, 0.3]]))
    assert fwd[1] < cam.xc and left[0] > cam.yc


def test_ocam_write_read_round_trip(tmp_path):
    cam = load_ocam_calib(EXAMPLE)
    write_ocam_calib(cam, tmp_path / "c.txt")
    again = load_ocam_calib(tmp_path / "c.txt")
    assert again.ss == pytest.approx(cam.ss) and again.invpol == pytest.approx(cam.invpol)


@pytest.mark.parametrize("text, what", [
    ("hello\n", "data lines"),
    ("5 1 2 3\n3 1 2 3\n1 2\n1 0 0\n480 640\n", "coefficient count"),
    ("3 -1 0 1\n3 1 2 3\n1 2\n1 0\n480 640\n", "affine"),
    ("3 -1 0 1\n3 1 2 3\n1 2\n1 0 0\n480 x\n", "non-number"),
    ("3 1 0 1\n3 1 2 3\n1 2\n1 0 0\n480 640\n", "ss\\[0\\] must be negative"),
])
def test_ocam_bad_file_names_file(tmp_path, text, what):
    p = tmp_path / "broken_calib.txt"
    p.write_text(text)
    with pytest.raises(ValueError, match=f"broken_calib.txt.*{what}"):
        load_ocam_calib(p)


def test_ocam_missing_file():
    with pytest.raises(ValueError, match="nope.txt"):
        load_ocam_calib(Path("/nonexistent/nope.txt"))


def test_load_camera_configs():
    assert {"equidistant185", "ocam_example"} <= set(camera_names())
    cam = load_camera("equidistant185")
    assert isinstance(cam, EquidistantFisheye) and cam.fov_deg == 185.0 and cam.size == (480, 480)
    assert isinstance(load_camera("ocam_example"), OCamModel)
    assert load_camera(CAMERA_DIR / "equidistant185.yaml") == cam
    hires = load_camera("equidistant185-880")   # paper 001's 880-pixel image disc
    assert hires.size == (880, 880) and hires.fov_deg == 185.0
    assert np.isclose(2 * hires.f * np.pi / 2, 880 * 180 / 185)   # horizon circle: 856 px across


def test_load_camera_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown camera 'fisheye9'.*equidistant185"):
        load_camera("fisheye9")
    bad = tmp_path / "bad.yaml"
    bad.write_text("model: equidistant\nfov: 185\n")
    with pytest.raises(ValueError, match=r"bad.yaml: fov: unknown key; valid keys: model, size, fov_deg"):
        load_camera(bad)
    bad.write_text("model: pinhole\n")
    with pytest.raises(ValueError, match="bad.yaml: model: expected one of equidistant, ocam, got 'pinhole'"):
        load_camera(bad)
    bad.write_text("model: equidistant\nsize: 480\n")
    with pytest.raises(ValueError, match=r"bad.yaml: size: expected a list of 2 items, got 480"):
        load_camera(bad)
    bad.write_text("model: ocam\ncalib: missing.txt\n")
    with pytest.raises(ValueError, match="missing.txt"):
        load_camera(bad)
