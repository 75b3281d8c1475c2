"""``panonav capture`` with the emulator PTU and an image-folder camera of rendered fisheye frames:
the dataset verifies, ``evaluate fleer-pose`` runs on it, reruns resume, HDR series fuse."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from hil_frames import GRID, OCAM, TILTS
from hil_frames import render_fisheye_frames as _render_frames

from agents.cli import main
from sim.capture.verify import verify_dataset
from sim.hil.camera import FolderCamera, OpenCVCamera, open_camera
from sim.hil.capture import capture, pan_for_heading
from sim.hil.emulator import EmulatorConfig, PTUEmulator
from sim.hil.poses import load_poses
from sim.hil.ptu import open_ptu
from vpr.data.dataset import open_dataset


def _poses(tmp: Path, **extra) -> Path:
    p = tmp / "poses.yaml"
    doc = {"setting": "gantry-hw", "variant": "day", "grid": GRID, "origin": [2.5, 2.5], **extra}
    p.write_text(yaml.safe_dump(doc))
    return p


@pytest.fixture
def emu():
    e = PTUEmulator(EmulatorConfig(time_scale=0.0))
    yield e
    e.close()


@pytest.mark.timeout(300)
def test_capture_cli_verify_and_evaluate(frames, emu, tmp_path, capsys):
    port = emu.serve_tcp(0)
    poses = _poses(tmp_path, positions={f"{i},{j}": [0.3 * i + 0.01, 0.3 * j] for i in range(3)
                                        for j in range(2)})
    out = tmp_path / "ds"
    argv = ["capture", "--camera", f"folder:{frames}", "--ptu", f"tcp://127.0.0.1:{port}",
            "--tilts", "0,5", "--poses", str(poses), "--out", str(out), "--calib", str(OCAM),
            "--formats", "pano288,pano384", "--no-prompt", "--json"]
    assert main(argv) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["images"] == 24 and res["captured"] == 24
    moves = [c for c in emu.log if c.startswith("TP") and len(c) > 2]
    assert moves[:2] == ["TP0", f"TP{round(5 / (185.1428 / 3600))}"]  # the PTU tilted per variant
    rep = verify_dataset(out)
    assert rep.ok, rep.problems
    assert main(["dataset", "verify", str(out)]) == 0
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["camera"]["model"] == "ocam" and (out / "calib_results.txt").is_file()
    assert [v["name"] for v in meta["settings"]["gantry-hw"]["variants"]] == ["day", "day-tiltx-p5"]
    assert meta["settings"]["gantry-hw"]["lighting"] == "real"  # a camera saw it, not a renderer
    ds = open_dataset(out)
    assert [v.tilt_deg for v in ds.variants("gantry-hw")] == pytest.approx([0.0, 5.0])
    index = (out / "index.csv").read_text().splitlines()
    assert len(index) == 25 and ",0.01," in index[1]  # measured x of node (0, 0)
    img = cv2.imread(str(out / "images/gantry-hw/day/pano288/1_1_0.png"), cv2.IMREAD_UNCHANGED)
    assert img.shape == (48, 288) and img.std() > 10  # a real view, not blank
    capsys.readouterr()
    # the fleer-pose experiment with fewer random pairs (the preset's 1500 take ~15 s here)
    exp = yaml.safe_load((Path(__file__).resolve().parents[3] / "configs/experiments/fleer-pose.yaml")
                         .read_text())
    exp["pose"].update(same_pairs=100, cross_pairs=100, runtime_pairs=10, min_bin_count=5)
    (tmp_path / "fleer-pose.yaml").write_text(yaml.safe_dump(exp))
    assert main(["evaluate", str(tmp_path / "fleer-pose.yaml"), "--dataset", str(out), "--out",
                 str(tmp_path / "rep"), "--json"]) == 0
    methods = json.loads(capsys.readouterr().out)
    assert "minwarping" in methods and methods["minwarping"]["same_orientation_count"] > 0
    # a rerun finds every job done and captures nothing (no frame is read)
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["captured"] == 0


@pytest.mark.timeout(120)
def test_interrupted_capture_resumes_with_prompts(frames, emu, tmp_path):
    poses = load_poses(_poses(tmp_path))  # no positions: the operator is asked
    out = tmp_path / "ds"
    answers = iter(["", "0.31 0.0", "", "junk", "0.3 0.3", "", ""])
    asked = []

    def ask(prompt: str) -> str:
        asked.append(prompt)
        return next(answers)

    cam = FolderCamera(frames)
    with open_ptu(f"tcp://127.0.0.1:{emu.serve_tcp(0)}", timeout_s=0.5) as ptu:
        class Dying:  # the camera dies after 5 frames (a pulled cable)
            name, supports_exposure = cam.name, False

            def grab(self):
                if cam.index == 5:
                    raise OSError("camera unplugged")
                return cam.grab()

        with pytest.raises(OSError):
            capture(Dying(), ptu, poses, out, tilts_deg=TILTS, calib=OCAM, ask=ask)
        assert not (out / "index.parquet").exists()
        assert len(list((out / "records").rglob("*.json"))) == 5
        first = len(asked)
        res = capture(cam, ptu, poses, out, tilts_deg=TILTS, calib=OCAM, ask=ask)
    assert res.captured == 7 and res.skipped == 5
    assert first == 3 and len(asked) == 7  # nodes 0,0 1,0 2,0 asked once; "junk" asked again
    assert verify_dataset(out).ok
    index = (out / "index.csv").read_text().splitlines()
    assert any(line.startswith("gantry-hw,day,1,0,0,0.31,") for line in index)


@pytest.mark.timeout(120)
def test_hdr_series_from_folder(emu, tmp_path):
    folder = tmp_path / "hdr"
    _render_frames(folder, (0.0,), hdr=True)
    poses = load_poses(_poses(tmp_path))
    cam = open_camera(f"folder:{folder}")
    assert cam.supports_exposure
    with open_ptu(f"tcp://127.0.0.1:{emu.serve_tcp(0)}", timeout_s=0.5) as ptu:
        times = [0.032, 0.016, 0.008]
        res = capture(cam, ptu, poses, tmp_path / "ds", hdr=True, exposure_times_s=times,
                      calib=OCAM, ask=lambda _: "", formats=("pano288",))
    assert res.images == 6 and verify_dataset(tmp_path / "ds").ok
    img = cv2.imread(str(tmp_path / "ds/images/gantry-hw/day/pano288/0_0_0.png"), cv2.IMREAD_UNCHANGED)
    assert img.dtype == np.uint16 and img.max() > 30000  # log tone mapping spans the 16-bit range


def test_limits_checked_before_any_motion(frames, emu, tmp_path):
    poses = load_poses(_poses(tmp_path, headings_deg=[0, 180]))
    with open_ptu(f"tcp://127.0.0.1:{emu.serve_tcp(0)}", timeout_s=0.5) as ptu:
        n = len(emu.log)
        with pytest.raises(ValueError, match="beyond the unit's limits"):
            capture(FolderCamera(frames), ptu, poses, tmp_path / "ds", calib=OCAM, ask=None)
        assert not [c for c in emu.log[n:] if c[:2] in ("PP", "TP") and len(c) > 2]
    assert pan_for_heading(270) == -90.0 and pan_for_heading(180) == -180.0


def test_camera_sources_and_errors(frames, tmp_path):
    cam = OpenCVCamera(str(frames / "%04d.png"))  # cv2.VideoCapture over an image sequence
    a = cam.grab()
    assert a.shape == (480, 640, 3) and a.dtype == np.uint8
    assert np.array_equal(a, FolderCamera(frames).grab())
    assert not cam.supports_exposure
    with pytest.raises(ValueError, match="does not support manual exposure"):
        cam.grab_exposures([0.01, 0.02])
    cam.close()
    with pytest.raises(ValueError, match="single image"):
        FolderCamera(frames).grab_exposures([0.01, 0.02])
    with pytest.raises(ValueError, match="expected folder:PATH"):
        open_camera("webcam")
    with pytest.raises(ValueError, match="not a folder"):
        open_camera(f"folder:{tmp_path / 'nope'}")
    with pytest.raises(ImportError, match=r"pip install 'panonav\[ids\]'"):
        open_camera("ids:0")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no images"):
        FolderCamera(tmp_path / "empty")


def test_poses_file_errors(tmp_path):
    bad = tmp_path / "p.yaml"
    for doc, match in (({"setting": "x", "grid": GRID, "speed": 1}, "unknown key"),
                       ({"grid": GRID}, "setting: missing"),
                       ({"setting": "x", "grid": GRID, "positions": {"9,9": [0, 0]}}, "outside"),
                       ({"setting": "Bad Name", "grid": GRID}, "lower-case name")):
        bad.write_text(yaml.safe_dump(doc))
        with pytest.raises(ValueError, match=match):
            load_poses(bad)


def test_foreign_folder_left_untouched(frames, tmp_path):
    out = tmp_path / "ds"
    out.mkdir()
    (out / "metadata.json").write_text(json.dumps({"format": "panonav-grid-dataset", "name": "other",
                                                   "spec": {"name": "other"}}))
    (out / "calib_results.txt").write_text("keep")
    poses = load_poses(_poses(tmp_path))
    with pytest.raises(ValueError, match="another capture"):
        capture(FolderCamera(frames), None, poses, out, calib=OCAM, ask=lambda _: "")
    assert (out / "calib_results.txt").read_text() == "keep" and not (out / "camera.yaml").exists()
    with pytest.raises(ValueError, match="without a PTU"):
        capture(FolderCamera(frames), None, poses, tmp_path / "new", tilts_deg=(0, 5), ask=None)
