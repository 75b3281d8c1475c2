"""End-to-end tests of ``panonav home`` through agents.cli.main with PNGs in tmp_path."""

from __future__ import annotations

import json
import re

import cv2
import numpy as np
import pytest

from agents.cli import main
from vpr.holistic.backends import backend_names
from vpr.holistic.synthetic import random_scene, relative_pose, render


@pytest.fixture(scope="module")
def pngs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("home")
    scene = random_scene(seed=21)
    ps, pc = (0.0, 0.0, 0.2), (0.3, 0.2, -0.4)
    paths = {}
    for name, pose in (("snapshot", ps), ("current", pc)):
        paths[name] = str(folder / f"{name}.png")
        assert cv2.imwrite(paths[name], render(scene, *pose))
    paths["colour"] = str(folder / "colour.png")
    cv2.imwrite(paths["colour"], np.zeros((48, 288, 3), np.uint8))
    paths["small"] = str(folder / "small.png")
    cv2.imwrite(paths["small"], np.zeros((40, 200), np.uint8))
    return paths, relative_pose(ps, pc)


def test_home_json_minwarping(pngs, capsys):
    paths, (alpha, psi) = pngs
    assert main(["home", paths["snapshot"], paths["current"], "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"alpha_deg", "psi_deg", "home_vector_deg", "distance", "method", "backend"}
    assert out["method"] == "minwarping" and out["backend"] == "native"
    assert abs(out["psi_deg"] - np.degrees(psi)) <= 3.75
    assert abs(out["alpha_deg"] - np.degrees(alpha)) <= 7.5
    home = (out["alpha_deg"] + 180 - out["psi_deg"] + 180) % 360 - 180
    assert out["home_vector_deg"] == pytest.approx(home)


@pytest.mark.parametrize("backend", backend_names())
def test_home_text_and_compass(pngs, capsys, backend):
    paths, (_, psi) = pngs
    args = ["home", paths["snapshot"], paths["current"], "--method", "compass", "--backend", backend]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "psi:" in text and "distance:" in text and "home vector:" in text
    assert main(["home", paths["snapshot"], paths["current"], "--method", "compass", "--json",
                 "--backend", backend]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["alpha_deg"] is None and out["home_vector_deg"] is None
    assert abs(out["psi_deg"] - np.degrees(psi)) <= 10.0


def test_home_preset(pngs, capsys):
    paths, _ = pngs
    assert main(["home", paths["snapshot"], paths["current"], "--preset", "fast"]) == 0
    assert "alpha:" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["missing.png"], "no such image file"),
        (["small"], "expected \\[48, 288\\]"),
        (["current", "--preset", "nope"], "expected one of"),
        (["current", "--method", "compass", "--preset", "fast"], "--preset"),
    ],
)
def test_home_errors_exit_2(pngs, capsys, tmp_path, extra, match):
    paths, _ = pngs
    first = paths.get(extra[0], str(tmp_path / extra[0]))
    assert main(["home", paths["snapshot"], first, *extra[1:]]) == 2
    err = capsys.readouterr().err
    assert err.startswith("panonav: error:") and re.search(match, err)


def test_home_rejects_bad_choice(pngs):
    paths, _ = pngs
    assert main(["home", paths["snapshot"], paths["current"], "--backend", "gpu"]) == 2
