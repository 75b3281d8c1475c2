"""Dataset capture through the photometric camera: spec keys, continuous random yaw, determinism,
per-variant metering, 12-bit PNGs, HDR brackets from radiance, the classic stand-in radiance."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

from sim.capture.plan import plan_jobs
from sim.capture.spec import validate_spec
from sim.capture.worker import JobRenderer, job_seed, resolve_origins

BASE = {"name": "cam", "seed": 5, "formats": ["pano288"], "headings_deg": [0, 90],
        "settings": [{"name": "lab", "grid": {"layout": "square", "spacing": 0.15, "nx": 2, "ny": 1},
                      "variants": ["day", "night"]}]}


def _spec(**extra):
    return validate_spec({**BASE, **extra}, "cam.yaml")


def test_spec_keys_validated():
    s = _spec(random_yaw=True, lighting="classic", photometric="fleer")
    assert s.random_yaw and s.lighting == "classic" and s.photometric == {"preset": "fleer"}
    assert s.photometric_params().exposure_mode == "auto"
    assert _spec().photometric_params() is None and _spec().lighting is None
    with pytest.raises(ValueError, match="cam.yaml: random_yaw: .*exclude each other"):
        _spec(random_yaw=True, random_shift=True)
    with pytest.raises(ValueError, match="cam.yaml: lighting: expected one of classic, baked"):
        _spec(lighting="pbr")
    with pytest.raises(ValueError, match="cam.yaml: photometric: unknown key 'gian'"):
        _spec(photometric={"gian": 2.0})
    with pytest.raises(ValueError, match="cam.yaml: photometric: bits must be 8 or 12"):
        _spec(photometric={"preset": "fleer", "bits": 16})


def test_continuous_random_yaw_plan():
    jobs = plan_jobs(_spec(random_yaw=True))
    again = plan_jobs(_spec(random_yaw=True))
    assert [j.yaw for j in jobs] == [j.yaw for j in again]
    yaws = np.array([j.yaw for j in jobs])
    assert np.all((yaws >= 0) & (yaws < 2 * math.pi)) and all(j.shift == 0 for j in jobs)
    steps = np.rad2deg(yaws) / 3.75  # not on MinWarping's 96-step psi grid, nor on the headings
    assert np.all(np.abs(steps - np.rint(steps)) > 1e-6)
    assert len(set(np.round(yaws, 9))) == len(jobs)
    plain = plan_jobs(_spec())
    assert [j.yaw for j in plain] == [math.radians(j.heading) for j in plain]


def _tilt_spec(r: float = 3.0, **variant):
    variants = ["day", {"name": "day-rough", "scene_variant": "day", "random_tilt_deg": r, **variant}]
    return validate_spec({**BASE, "settings": [{**BASE["settings"][0], "variants": variants}]}, "cam.yaml")


def test_random_tilt_per_image_plan_and_metadata():
    from sim.capture.engine import build_metadata
    from sim.capture.plan import plan_table
    from sim.capture.spec import spec_from_dict
    from vpr.data.dataset import GridDataset

    spec = _tilt_spec(3.0)
    jobs = plan_jobs(spec)
    rough = [j for j in jobs if j.variant == "day-rough"]
    plain = [j for j in jobs if j.variant == "day"]
    assert all(j.tilt_x == 0.0 and j.tilt_y == 0.0 for j in plain)
    t = np.array([(j.tilt_x, j.tilt_y) for j in rough])
    mag = np.degrees(np.hypot(t[:, 0], t[:, 1]))
    assert np.all(mag <= 3.0 + 1e-12) and np.all(mag > 0.0)
    assert len(set(map(tuple, t.round(12)))) == len(rough)
    assert [(j.tilt_x, j.tilt_y) for j in plan_jobs(_tilt_spec(3.0))] == [(j.tilt_x, j.tilt_y) for j in jobs]
    # on top of a fixed tilt; another seed draws other tilts
    shifted = [j for j in plan_jobs(_tilt_spec(3.0, tilt_y_deg=2.0)) if j.variant == "day-rough"]
    assert np.allclose([j.tilt_y - math.radians(2.0) for j in shifted], t[:, 1])
    other = validate_spec({**spec.to_dict(), "seed": 6}, "cam.yaml")
    assert [j.tilt_x for j in plan_jobs(other) if j.variant == "day-rough"] != list(t[:, 0])
    # recorded in the ground truth (index) and metadata; absent from the metadata of plain variants
    table = plan_table(spec, jobs)
    sel = table["variant"] == "day-rough"
    assert np.array_equal(table["tilt_x"][sel], t[:, 0]) and np.array_equal(table["tilt_y"][sel], t[:, 1])
    variants = spec.to_dict()["settings"][0]["variants"]
    assert "random_tilt_deg" not in variants[0] and variants[1]["random_tilt_deg"] == 3.0
    assert spec_from_dict(spec.to_dict()).settings[0].variants[1].random_tilt_deg == 3.0
    ds = GridDataset(build_metadata(spec, {"lab": (0.0, 0.0)}), table, source="plan")
    info = {v.name: v for v in ds.variants("lab")}
    assert info["day"].upright and not info["day-rough"].upright
    assert info["day-rough"].tilt_label == "tilt-random3"
    assert set(ds.appearance_subsets("lab")) == {"tilt-random3-constant"}
    with pytest.raises(ValueError, match=r"cam.yaml: settings\[0\].variants\[1\].random_tilt_deg"):
        _tilt_spec(-1.0)


@pytest.fixture(scope="module")
def camera_spec():
    return _spec(formats=["pano288", "pano384"], random_yaw=True,
                 photometric={"preset": "fleer", "exposure_mode": "variant"})


@pytest.fixture(scope="module")
def rendered(camera_spec):
    origins = resolve_origins(camera_spec)
    jobs = plan_jobs(camera_spec)
    r = JobRenderer(camera_spec, origins)
    try:
        forward = {j.key: r.render(j) for j in jobs}
    finally:
        r.close()
    r = JobRenderer(camera_spec, origins)  # a fresh worker taking the jobs in reverse order
    try:
        backward = {j.key: r.render(j) for j in reversed(jobs)}
        cap = next(iter(r._settings.values())).capture
    finally:
        r.close()
    return jobs, forward, backward, cap


def test_camera_images_deterministic_whatever_the_order(rendered):
    jobs, forward, backward, cap = rendered
    for j in jobs:
        for fmt in ("pano288", "pano384"):
            assert forward[j.key][fmt].dtype == np.uint8
            assert np.array_equal(forward[j.key][fmt], backward[j.key][fmt]), (j.key, fmt)
    assert job_seed(_spec(), jobs[0], "pano288") != job_seed(_spec(), jobs[1], "pano288")
    # "variant" metering: one exposure per (setting, variant, format), night longer than day
    exp = cap._exposure
    assert set(exp) == {("lab", v, f) for v in ("day", "night") for f in ("pano288", "pano384")}
    assert exp[("lab", "night", "pano288")].total != exp[("lab", "day", "pano288")].total


def test_noise_differs_between_images_of_one_pose(camera_spec):
    a, b = plan_jobs(camera_spec)[:2]
    assert job_seed(camera_spec, a, "pano288") != job_seed(camera_spec, a, "pano384")
    assert job_seed(camera_spec, a, "pano288") != job_seed(camera_spec, b, "pano288")


def test_twelve_bit_and_hdr_outputs():
    spec = _spec(photometric={"preset": "fleer", "bits": 12})
    job = plan_jobs(spec)[0]
    r = JobRenderer(spec, resolve_origins(spec))
    try:
        img = r.render(job)["pano288"]
        assert img.dtype == np.uint16 and np.array_equal(img >> 12, img & 0xF)  # high 12 bits replicated
        assert 0.3 < img.mean() / 65535 < 0.6  # auto exposure to the target mean
        hdrs = {}
        for tonemap in ("bracket", "image"):
            hdr_spec = _spec(photometric="fleer", hdr=True, hdr_exposures=3, hdr_tonemap=tonemap)
            r2 = JobRenderer(hdr_spec, resolve_origins(hdr_spec))
            try:
                hdrs[tonemap] = r2.render(plan_jobs(hdr_spec)[0])["pano288"]
            finally:
                r2.close()
        h = hdrs["image"]  # the image's own darkest .. brightest pixel span the output range
        assert h.dtype == np.uint16 and h.min() == 0 and h.max() == 65535
        h = hdrs["bracket"].astype(np.int64)  # the bracket's recordable range: inside, most of it
        assert hdrs["bracket"].dtype == np.uint16 and (h.max() - h.min()) > 0.4 * 65535
        assert not np.array_equal(hdrs["bracket"], hdrs["image"])
    finally:
        r.close()


def test_classic_stand_in_radiance_and_lighting_key():
    import mujoco

    from sim.camera.photometric import srgb_to_linear
    from sim.render.radiance import render_radiance, yields_radiance
    from sim.render.renderer import PanoramaRenderer
    from sim.world.builder import build_scene

    scene = build_scene("lab", None, face_size=32, lighting="classic")
    data = mujoco.MjData(scene.model)
    with PanoramaRenderer(scene.model, list(scene.camera_names), face_size=32) as r:
        scene.set_rig_pose(data, *scene.default_pose[:2], 0.0, 0.0, 0.0)
        assert not yields_radiance(r)
        rad = render_radiance(r, data, "pano288")
        ref = srgb_to_linear(r.render(data, "pano288").astype(np.float32) / 255)
        assert rad.dtype == np.float32 and np.allclose(rad, ref, rtol=1e-6, atol=1e-7)
    if "lighting" not in inspect.signature(build_scene).parameters:
        spec = _spec(lighting="baked")
        with pytest.raises(ValueError, match="lighting 'baked' is not available"):
            resolve_origins(spec)


def test_metering_variant_shared_by_rearranged_and_tilted_variants():
    spec = _spec(settings=[{"name": "lab", "grid": {"layout": "square", "spacing": 0.15, "nx": 1, "ny": 1},
                            "variants": ["day", "night",
                                         {"name": "moved", "scene_variant": "night", "illumination": "day",
                                          "arrangement": "moved"}],
                            "tilt": {"of": ["night"], "axes": ["x"], "angles_deg": [5]}}],
                 photometric={"preset": "fleer", "exposure_mode": "variant"}, headings_deg=[0])
    s = spec.setting("lab")
    assert [s.metering_variant(v).name for v in ("day", "night", "moved", "night-tiltx-p5")] == \
        ["day", "night", "day", "night"]
    with pytest.raises(KeyError, match="no variant 'dusk'"):
        s.metering_variant("dusk")
    jobs = plan_jobs(spec)
    images = {}
    for order in (jobs, list(reversed(jobs))):  # the metering view does not depend on job order
        r = JobRenderer(spec, resolve_origins(spec))
        try:
            images[len(images)] = {j.key: r.render(j)["pano288"] for j in order}
            cap = next(iter(r._settings.values())).capture
        finally:
            r.close()
        assert set(cap._exposure) == {("lab", "day", "pano288"), ("lab", "night", "pano288")}
    assert all(np.array_equal(images[0][k], images[1][k]) for k in images[0])


def test_hdr_tonemap_key_and_legacy_metadata():
    from sim.capture.spec import spec_from_dict

    assert _spec(hdr=True).hdr_tonemap == "bracket"
    with pytest.raises(ValueError, match="cam.yaml: hdr_tonemap: expected one of bracket, image"):
        _spec(hdr=True, hdr_tonemap="reinhard")
    d = _spec(hdr=True).to_dict()
    assert d["hdr_tonemap"] == "bracket" and "hdr_tonemap" not in _spec().to_dict()
    assert spec_from_dict(d).hdr_tonemap == "bracket"
    legacy = {k: v for k, v in d.items() if k != "hdr_tonemap"}  # written before the key existed
    assert spec_from_dict(legacy).hdr_tonemap == "image"
