"""End-to-end tests of ``panonav scenes``, ``scenes export``, ``scenes gallery`` and ``render``."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import mujoco
import pytest

import scenes
from agents.cli import main


def test_scenes_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenes", "--json"]) == 0
    items = json.loads(capsys.readouterr().out)
    assert [it["name"] for it in items] == scenes.scene_names()
    for it in items:
        assert {"name", "variants", "extent", "default_pose"} <= set(it)
        x0, x1, y0, y1 = it["extent"]
        x, y, _ = it["default_pose"]
        assert x0 < x < x1 and y0 < y < y1 and len(it["variants"]) >= 8


def test_scenes_plain_lists_variants(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    assert "gantry-lab" in out and "lights-off" in out


def test_export_loads_with_from_xml_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenes", "export", "gantry-lab", "--variant", "cabinets-open", "--out", str(tmp_path)]) == 0
    path = Path(capsys.readouterr().out.strip())
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nlight > 0 and model.ncam == 5
    assert (
        main(["scenes", "export", "lab", "--variant", "ramp", "--out", str(tmp_path)]) == 2
    )  # lab has no ramp
    assert main(["scenes", "export", "lab", "--variant", "threshold", "--out", str(tmp_path)]) == 0


def test_render_json_and_image(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "p.png"
    assert (
        main(
            [
                "render",
                "--scene",
                "computer-lab",
                "--variant",
                "lights-off",
                "--format",
                "pano384",
                "--tilt-x",
                "5",
                "--out",
                str(out),
                "--json",
            ]
        )
        == 0
    )
    info = json.loads(capsys.readouterr().out)
    assert info["shape"] == [64, 384, 3] and info["pose"]["tilt_x_deg"] == 5.0
    assert info["pose"]["x"] == 4.5 and info["camera"]["model"]
    assert cv2.imread(str(out)).shape == (64, 384, 3)
    assert (
        main(["render", "--scene", "lab", "--x", "3.0", "--y", "3.0", "--yaw", "90", "--out", str(out)]) == 0
    )
    assert cv2.imread(str(out), cv2.IMREAD_UNCHANGED).shape == (48, 288)


@pytest.mark.parametrize(
    "argv, expect",
    [
        (["--scene", "no-such-room"], "unknown scene"),
        (["--scene", "lab", "--variant", "disco"], "unknown variant"),
        (["--scene", "lab", "--x", "40", "--y", "1"], "outside the room"),
        (["--scene", "lab", "--x", "7.1", "--y", "2.8"], "inside furniture"),
        (["--scene", "lab", "--tilt-y", "-16"], "tilt range"),
    ],
)
def test_render_bad_input_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv, expect) -> None:
    assert main(["render", *argv, "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert expect in err and "Traceback" not in err and err.count("\n") == 1


def test_render_malformed_yaml_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: lab\nroom: {size: [3, 3]\n")
    assert main(["render", "--scene", str(bad), "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "malformed YAML" in err and str(bad) in err and "Traceback" not in err


@pytest.mark.slow
def test_gallery(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "g.png"
    assert (
        main(["scenes", "gallery", "--out", str(out), "--scenes", "lab", "short-hallway", "--variants", "2"])
        == 0
    )
    captured = capsys.readouterr()
    assert captured.out == f"{out}\n"  # stdout: the written path only
    # progress on stderr: the bake bar (4 variants; cached ones count too), then one step per setting
    assert "bake" in captured.err and "4/4" in captured.err
    assert "gallery" in captured.err and "2/2" in captured.err
    img = cv2.imread(str(out))
    assert img is not None and img.shape[0] > 100 and img.std() > 10
