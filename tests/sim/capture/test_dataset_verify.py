"""``dataset verify`` and ``dataset info`` on a small dataset written through the real writer
(synthetic images: no renderer needed)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from sim.capture import writer
from sim.capture.cli import main
from sim.capture.engine import build_metadata
from sim.capture.plan import plan_jobs
from sim.capture.spec import DatasetSpec, validate_spec
from sim.capture.verify import verify_dataset

SPEC = {
    "name": "verify-me", "seed": 3, "formats": ["pano288"], "headings_deg": [0, 180],
    "settings": [{"name": "lab", "grid": {"layout": "square", "spacing": 0.2, "nx": 3, "ny": 2},
                  "variants": ["day", "night"]}],
}


def write_fake_dataset(out: Path, spec: DatasetSpec) -> None:
    """A complete dataset of random 288x48 images, written like ``generate`` writes one."""
    jobs = plan_jobs(spec)
    writer.write_metadata(out, build_metadata(spec, {s.name: (1.0, 1.0) for s in spec.settings}))
    rng = np.random.default_rng(0)
    for job in jobs:
        img = rng.integers(0, 256, (48, 288), dtype=np.uint8)
        writer.commit_job(out, job, {f: writer.encode_png(img) for f in spec.formats})
    writer.write_index(out, writer.read_records(out, jobs))


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("pristine") / "ds"
    write_fake_dataset(out, validate_spec(SPEC))
    return out


@pytest.fixture()
def ds(pristine: Path, tmp_path: Path) -> Path:
    out = tmp_path / "ds"
    shutil.copytree(pristine, out)
    return out


def _verify(ds: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = main(["verify", str(ds)])
    return code, capsys.readouterr().out


def test_intact_dataset_verifies(ds: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out = _verify(ds, capsys)
    assert code == 0 and out.startswith("OK: 24 images"), out


def test_corrupted_png(ds: Path, capsys: pytest.CaptureFixture[str]) -> None:
    victim = ds / "images/lab/night/pano288/1_1_180.png"
    data = bytearray(victim.read_bytes())
    data[60:80] = b"\x00" * 20
    victim.write_bytes(bytes(data))
    code, out = _verify(ds, capsys)
    assert code == 1
    assert "images/lab/night/pano288/1_1_180.png: checksum mismatch (corrupted file" in out


def test_missing_file(ds: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (ds / "images/lab/day/pano288/0_0_0.png").unlink()
    code, out = _verify(ds, capsys)
    assert code == 1 and "images/lab/day/pano288/0_0_0.png: file missing" in out


def test_index_row_pointing_nowhere(ds: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = writer.read_records(ds, plan_jobs(validate_spec(SPEC)))
    ghost = {**rows[0], "ix": 99, "path": "images/lab/day/pano288/99_0_0.png"}
    writer.write_index(ds, [*rows, ghost])
    code, out = _verify(ds, capsys)
    assert code == 1
    assert "index row 24: images/lab/day/pano288/99_0_0.png: file missing (the row points nowhere)" in out
    assert "not in the dataset's plan" in out


def test_extra_file_and_index_mismatch(ds: Path, capsys: pytest.CaptureFixture[str]) -> None:
    shutil.copy(ds / "images/lab/day/pano288/0_0_0.png", ds / "images/lab/day/pano288/stray.png")
    csv = (ds / "index.csv").read_text().splitlines()
    (ds / "index.csv").write_text("\n".join(csv[:-1]) + "\n")
    rep = verify_dataset(ds)
    assert not rep.ok
    assert any("stray.png: extra file" in p for p in rep.problems)
    assert "index.parquet and index.csv differ" in rep.problems


def test_not_a_dataset(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # issue 17: verify says "not a dataset folder" with exit 2, as info does
    assert main(["verify", str(tmp_path)]) == 2
    assert "not a dataset folder" in capsys.readouterr().err
    assert main(["info", str(tmp_path)]) == 2
    assert "not a dataset folder" in capsys.readouterr().err


def test_dataset_without_metadata_is_a_problem_not_a_usage_error(ds: Path, capsys) -> None:
    (ds / "metadata.json").unlink()
    code, out = _verify(ds, capsys)
    assert code == 1 and "metadata.json: missing" in out


def test_info_json(ds: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", str(ds), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["images"] == 24
    assert info["settings"] == ["lab"] and info["variants"] == ["day", "night"]
    assert info["formats"] == ["pano288"]
    assert info["format_details"]["pano288"]["row_elevations_deg"][0] == 75.0
    assert main(["info", str(ds)]) == 0
    assert "lab (test): square grid 3x2" in capsys.readouterr().out
    assert info["missing_images"] == 0


def test_info_says_when_images_are_missing(ds: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 17: ``dataset info`` on a dataset whose images were deleted said nothing."""
    for p in list((ds / "images").rglob("*.png"))[:5]:
        p.unlink()
    assert main(["info", str(ds), "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["missing_images"] == 5
    assert "warning: 5 of the 24 images in the index are missing" in cap.err


def test_generate_cli_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["generate", "no-such-preset", "--out", str(tmp_path)]) == 2
    assert "unknown dataset preset 'no-such-preset'" in capsys.readouterr().err
    assert main(["generate", "fleer-small", "--out", str(tmp_path), "--workers", "0"]) == 2
    assert "argument --workers: expected an integer in [1, 256], got '0'" in capsys.readouterr().err


def test_panonav_cli_dataset_commands(ds: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from agents.cli import build_parser
    from agents.cli import main as panonav

    try:
        build_parser().parse_args(["dataset", "info", str(ds)])
    except SystemExit:
        pytest.skip("`panonav dataset` not wired yet: sim/cli.py must call sim.capture.cli.register")
    assert panonav(["dataset", "info", str(ds), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["images"] == 24
    assert panonav(["dataset", "verify", str(ds)]) == 0
    (ds / "images/lab/day/pano288/0_0_0.png").unlink()
    assert panonav(["dataset", "verify", str(ds)]) == 1


def test_metadata_keeps_spec_order(tmp_path: Path) -> None:
    raw = {**SPEC, "settings": [{**SPEC["settings"][0], "name": "office"}, SPEC["settings"][0]]}
    spec = validate_spec(raw)
    writer.write_metadata(tmp_path, build_metadata(spec, {"office": (1.0, 1.0), "lab": (1.0, 1.0)}))
    meta = writer.read_metadata(tmp_path)
    assert meta is not None and list(meta["settings"]) == ["office", "lab"]
