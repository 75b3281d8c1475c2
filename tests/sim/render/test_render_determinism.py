"""Renders are bit-identical across processes; GL backend selection and fallback; variants."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest

from sim.render.bench import build_test_room
from sim.render.renderer import PanoramaRenderer

RENDER_SCRIPT = textwrap.dedent("""
    import hashlib, json, sys
    import mujoco, numpy as np
    {patch}
    from sim.render.bench import build_test_room
    from sim.render.renderer import PanoramaRenderer
    from sim.render import gl_context
    m, names = build_test_room()
    d = mujoco.MjData(m)
    d.mocap_pos[0] = [0.4, -0.3, 0.09]
    d.mocap_quat[0] = [0.97, 0.05, 0.03, 0.2]
    mujoco.mj_forward(m, d)
    out = {{}}
    with PanoramaRenderer(m, names, backend={backend!r}) as r:
        imgs = r.render_many(d, ["pano288", "pano384", "fisheye"])
        imgs["depth"] = r.render_depth(d, "pano384")
        for k, v in imgs.items():
            out[k] = hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest()
        out["mean288"] = float(imgs["pano288"].mean())
    out["backend"] = gl_context.active_backend()
    print(json.dumps(out))
""")


def _run(backend=None, patch="", env_extra=None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env.update(env_extra or {})
    code = RENDER_SCRIPT.format(backend=backend, patch=patch)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=120)


def _json(proc: subprocess.CompletedProcess) -> dict:
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_bit_identical_across_processes():
    a, b = _json(_run()), _json(_run())
    assert a == b
    assert a["backend"] == "egl"


@pytest.mark.slow
def test_osmesa_backend_and_automatic_fallback():
    explicit = _run(backend="osmesa")
    if explicit.returncode != 0 and "libosmesa6" in explicit.stderr:
        pytest.skip("OSMesa not installed (apt-get install -y libosmesa6)")
    osm = _json(explicit)
    assert osm["backend"] == "osmesa"
    patch = textwrap.dedent("""
        from sim.render import gl_context
        _orig = gl_context._try
        def _fail_egl(backend, w, h):
            if backend == "egl":
                raise RuntimeError("simulated EGL failure")
            return _orig(backend, w, h)
        gl_context._try = _fail_egl
    """)
    fallback = _json(_run(patch=patch))
    assert fallback["backend"] == "osmesa"
    assert fallback["pano288"] == osm["pano288"]
    egl = _json(_run())
    assert abs(egl["mean288"] - osm["mean288"]) < 2.0  # same scene, both software rasterisers


def test_no_backend_gives_install_hint():
    patch = textwrap.dedent("""
        from sim.render import gl_context
        def _fail(backend, w, h):
            raise OSError(f"cannot load lib for {backend}")
        gl_context._try = _fail
    """)
    proc = _run(patch=patch)
    assert proc.returncode != 0
    last = proc.stderr.strip().splitlines()[-1]
    assert "RuntimeError: no headless OpenGL backend works" in last
    assert "libegl1 libegl-mesa0 libgl1-mesa-dri" in last and "libosmesa6" in last


def test_bad_backend_name():
    from sim.render.gl_context import create_context

    with pytest.raises(ValueError, match="backend must be one of"):
        create_context(64, 64, backend="glx")


@pytest.fixture(scope="module")
def room():
    model, names = build_test_room()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with PanoramaRenderer(model, names) as r:
        yield model, data, r


def test_same_process_repeatable_and_render_many_consistent(room):
    model, data, r = room
    a = r.render(data, "pano384")
    many = r.render_many(data, ["pano288", "pano384", "fisheye"])
    assert np.array_equal(a, many["pano384"])
    assert np.array_equal(r.render(data, "pano288"), many["pano288"])
    assert many["pano288"].shape == (48, 288) and many["fisheye"].shape == (480, 480, 3)


def test_variant_switches_without_new_renderer(room):
    model, data, r = room
    base = r.render(data, "pano384").astype(float)
    active = model.light_active.copy()
    try:
        model.light_active[:] = 0
        dark = r.render(data, "pano384").astype(float)
    finally:
        model.light_active[:] = active
    assert dark.mean() < 0.7 * base.mean()
    diffuse = model.light_diffuse.copy()
    try:
        model.light_diffuse[:] = diffuse * [1.0, 0.3, 0.3]  # reddish light
        red = r.render(data, "pano384").astype(float)
    finally:
        model.light_diffuse[:] = diffuse
    assert red[..., 0].mean() - red[..., 2].mean() > base[..., 0].mean() - base[..., 2].mean() + 5
    assert np.array_equal(r.render(data, "pano384").astype(float), base)


def test_options_and_dtypes(room):
    model, data, r = room
    raw = r.render(data, "pano288")
    filt = r.render(data, "pano288", prefilter=True)
    assert filt.shape == raw.shape and np.abs(np.diff(filt.astype(float), axis=1)).mean() < \
        np.abs(np.diff(raw.astype(float), axis=1)).mean()
    eq = r.render(data, "pano384", equalize=True)
    assert eq.shape == (64, 384, 3)
    f = r.render(data, "pano384full", dtype="float32")
    assert f.dtype == np.float32 and f.shape == (99, 384, 3) and 0 <= f.min() and f.max() <= 1
    assert r.render(data, "fisheye", prefilter=True).shape == (480, 480, 3)
    with pytest.raises(ValueError, match="dtype must be"):
        r.render(data, "pano288", dtype="int16")
    with pytest.raises(ValueError, match="unknown panorama format"):
        r.render(data, "pano999")


def test_exposures(room):
    model, data, r = room
    diffuse = model.light_diffuse.copy()
    images, times = r.render_exposures(data, "pano384", n=5)
    assert len(images) == 5 and times.tolist() == [4, 2, 1, 0.5, 0.25]
    means = [im.mean() for im in images]
    assert all(a > b for a, b in zip(means, means[1:], strict=False))
    assert np.array_equal(model.light_diffuse, diffuse)  # restored
    assert np.array_equal(images[2], r.render(data, "pano384"))


def test_renderer_bad_arguments(room):
    model, _, _ = room
    with pytest.raises(ValueError, match="5 cube cameras"):
        PanoramaRenderer(model, ["a"])
    with pytest.raises(ValueError, match=r"cameras \['nope'\] are not in the model"):
        PanoramaRenderer(model, ["rig_up", "rig_front", "rig_left", "rig_back", "nope"])


@pytest.mark.slow
def test_torch_optimizer_after_a_render_does_not_crash():
    """Mesa's LLVM and triton's LLVM clash unless triton loads first (gl_context preloads it)."""
    script = textwrap.dedent("""
        import mujoco, torch
        from sim.render.bench import build_test_room
        from sim.render.renderer import PanoramaRenderer
        m, names = build_test_room()
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        with PanoramaRenderer(m, names) as r:
            r.render(d, "pano288")
        torch.optim.Adam([torch.zeros(2, requires_grad=True)])
        print("ok")
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-2000:]
