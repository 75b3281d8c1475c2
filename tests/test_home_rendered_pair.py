"""Issue 17: ``panonav home`` on a rendered 0.5 m / 28.6 deg pair returned alpha 0.00 deg (true
-36.9 deg) with the ``default``, ``fleer`` and ``fast`` presets.

The pair: computer-lab (classic lighting, so that no bake is needed), S at the default pose (4.5,
3.5) m facing +x, C at S + (0.4, -0.3) m turned by +28.6 deg. Findings pinned here (numbers in the
README, "MinWarping on rendered pairs"): the kernel and the search are right (native = numpy
reference; the returned optimum scores below the true hypothesis), the ``default`` parameters
(NSAD without Table B.19's edge saturation) snap the bearing to the room's x axis on this pair,
the edge saturation removes it, and ``fleer`` and ``fast`` are different presets that give
different results (they were one configuration when the issue was filed).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import cv2
import mujoco
import numpy as np
import pytest

from agents.cli import main
from sim.render.renderer import PanoramaRenderer
from sim.world.builder import build_scene
from vpr.holistic.minwarping import PRESETS, MinWarping

TRUE_ALPHA_DEG = math.degrees(math.atan2(-0.3, 0.4))  # -36.87
TRUE_PSI_DEG = 28.6


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


@pytest.fixture(scope="module")
def pair() -> tuple[np.ndarray, np.ndarray]:
    """uint8 ``[48, 288]`` pano288 snapshot and current view of the issue's pair."""
    scene = build_scene("computer-lab", lighting="classic")
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    x, y, _ = scene.default_pose
    with PanoramaRenderer(scene.model, list(scene.camera_names)) as r:
        scene.set_rig_pose(data, x, y, 0.0)
        snapshot = r.render(data, "pano288")
        scene.set_rig_pose(data, x + 0.4, y - 0.3, math.radians(TRUE_PSI_DEG))
        current = r.render(data, "pano288")
    return snapshot, current


def _errors(result) -> tuple[float, float]:
    return (abs(_wrap_deg(math.degrees(result.alpha) - TRUE_ALPHA_DEG)),
            abs(_wrap_deg(math.degrees(result.psi) - TRUE_PSI_DEG)))


def test_no_kernel_or_search_bug_the_cost_minimum_is_off(pair):
    """native = numpy reference, and the true hypothesis scores worse than the returned one."""
    s, c = pair
    native = MinWarping(PRESETS["default"]).estimate(s, c, return_grid=True)
    reference = MinWarping(PRESETS["default"], backend="numpy").estimate(s, c)
    assert (native.alpha_col, native.psi_col) == (reference.alpha_col, reference.psi_col)
    assert native.distance == pytest.approx(reference.distance, abs=0.01)
    ia = round(TRUE_ALPHA_DEG % 360 / 3.75) % 96
    ip = round(TRUE_PSI_DEG / 3.75) % 96
    assert native.grid[ia, ip] > native.distance + 0.005  # the search found the global minimum
    assert math.degrees(native.alpha) == pytest.approx(0.0, abs=1e-9)  # snapped to the room's x axis
    assert _errors(native)[1] < 10  # the orientation is fine


def test_edge_saturation_removes_the_snap(pair):
    s, c = pair
    clipped = MinWarping(replace(PRESETS["default"], edge_clip=PRESETS["fleer"].edge_clip)).estimate(s, c)
    assert abs(math.degrees(clipped.alpha)) > 15 and max(_errors(clipped)) < 15  # here -26.25 deg
    assert max(_errors(MinWarping.preset("fleer").estimate(s, c))) < 10


def test_fleer_and_fast_presets_give_different_results(pair):
    s, c = pair
    fleer = MinWarping.preset("fleer").estimate(s, c)
    fast = MinWarping.preset("fast").estimate(s, c)
    default = MinWarping.preset("default").estimate(s, c)
    assert (fleer.alpha_col, fleer.psi_col) != (fast.alpha_col, fast.psi_col)
    assert fleer.distance != pytest.approx(fast.distance, abs=1e-3)  # mean of NSAD and NSADA
    # fast = default + compass acceleration 0.3: the compass keeps the right psi steps here
    assert (fast.alpha_col, fast.psi_col) == (default.alpha_col, default.psi_col)


def test_home_command_reports_the_same(pair, tmp_path: Path, capsys):
    """The issue's path: the two images as PNG files through ``panonav home --json``."""
    s, c = pair
    cv2.imwrite(str(tmp_path / "s.png"), s)
    cv2.imwrite(str(tmp_path / "c.png"), c)
    alphas = {}
    for preset in ("default", "fleer", "fast"):
        assert main(["home", str(tmp_path / "s.png"), str(tmp_path / "c.png"), "--preset", preset,
                     "--json"]) == 0
        alphas[preset] = json.loads(capsys.readouterr().out)["alpha_deg"]
    assert alphas["default"] == pytest.approx(0.0, abs=1e-9) and alphas["fast"] == alphas["default"]
    assert abs(_wrap_deg(alphas["fleer"] - TRUE_ALPHA_DEG)) < 10
