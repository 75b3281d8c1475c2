"""Broken sources through ``panonav dataset import``: one error line naming the file, exit 2,
no output folder (and no staging folder) left behind."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from layout_fixtures import (
    HORIZON,
    SPACING,
    VERT_RES,
    write_bob,
    write_folder,
    write_moeller,
    write_tiltsearch,
    write_vardy,
)

from agents.cli import main

GEOMETRY = ["--vert-res", repr(VERT_RES), "--horizon", repr(HORIZON)]


def _fails(tmp_path: Path, argv: list[str], capsys, *needles: str) -> str:
    out = tmp_path / "out"
    code = main(["dataset", "import", *argv, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("panonav: error: "), err
    for n in needles:
        assert n in err, err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.partial-")]
    return err


def _moeller(tmp_path: Path) -> Path:
    write_moeller(tmp_path / "src")
    return tmp_path / "src"


def test_wrong_db_line(tmp_path, capsys):
    src = _moeller(tmp_path)
    db = src / "lab_unf.db"
    db.write_text("96 2 4 5 6 0.05\n")  # horizon missing
    _fails(tmp_path, ["moeller-db", str(db), "--spacing", "0.1"], capsys, str(db),
           "expected 'w xmin xmax ymin ymax vertRes horizon'", "6 fields")
    db.write_text("96 2 4 5 6 0.05 20\n96 2 4 5 6 0.05 20\n")
    _fails(tmp_path, ["moeller-db", str(db), "--spacing", "0.1"], capsys, str(db), "one line")
    db.write_text("96 2 4 5 6 3.0 20\n")  # degrees per row instead of radians
    _fails(tmp_path, ["moeller-db", str(db), "--spacing", "0.1"], capsys, "outside (-90, 90)")


def test_missing_and_corrupt_images(tmp_path, capsys):
    src = _moeller(tmp_path)
    missing = src / "labnightunf" / "cv_4_6_bw3.pgm"
    missing.unlink()
    _fails(tmp_path, ["moeller-db", str(src), "--spacing", "0.1"], capsys, str(missing), "file missing")
    write_moeller(tmp_path / "src2")
    bad = tmp_path / "src2" / "labdayunf" / "cv_3_5_bw3.pgm"
    bad.write_bytes(bad.read_bytes()[:30])  # truncated: the header survives, the pixels do not
    _fails(tmp_path, ["moeller-db", str(tmp_path / "src2"), "--spacing", "0.1"], capsys, str(bad),
           "not a readable image")


def test_spacing_is_required(tmp_path, capsys):
    src = _moeller(tmp_path)
    _fails(tmp_path, ["moeller-db", str(src)], capsys, "--spacing METRES is required")


def test_bob_csv_missing_column(tmp_path, capsys):
    src = tmp_path / "bob"
    write_bob(src)
    table = src / "database_entries.csv"
    lines = table.read_text().splitlines()
    table.write_text("\n".join(", ".join(ln.split(", ")[:6] + ln.split(", ")[7:]) for ln in lines) + "\n")
    _fails(tmp_path, ["bob-grid", str(src), *GEOMETRY], capsys, str(table), "'Grid Y'")
    (src / "database_metadata.yaml").write_text("metadata:\n  grid: {}\n")
    _fails(tmp_path, ["bob-grid", str(src), *GEOMETRY], capsys, "database_metadata.yaml", "%YAML:1.0")


def test_tiltsearch_missing_txt_and_bad_fields(tmp_path, capsys):
    src = tmp_path / "tilt"
    write_tiltsearch(src)
    (src / "img002.txt").unlink()
    _fails(tmp_path, ["tiltsearch", str(src), "--spacing", "0.1"], capsys, str(src / "img002.txt"),
           "file missing")
    (src / "img002.txt").write_text("img002.pgm 1 2 0 0 0 0.05\n")
    _fails(tmp_path, ["tiltsearch", str(src), "--spacing", "0.1"], capsys, str(src / "img002.txt"),
           "8 fields")


def test_vardy_inconsistent_sizes(tmp_path, capsys):
    import cv2
    import numpy as np

    src = tmp_path / "vardy"
    write_vardy(src)
    odd = src / "original" / "2_1.pgm"
    cv2.imwrite(str(odd), np.zeros((24, 80), np.uint8))
    _fails(tmp_path, ["vardy", str(src), "--spacing", "0.1", *GEOMETRY], capsys, str(odd), "(24, 80)")


def test_folder_missing_image_and_existing_output(tmp_path, capsys):
    src = tmp_path / "mine"
    write_folder(src)
    (src / "shots" / "dim-11.png").unlink()
    _fails(tmp_path, ["folder", str(src), "--spacing", "0.1", *GEOMETRY], capsys,
           str(src / "shots" / "dim-11.png"), "file missing")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "keep.txt").write_text("mine")
    code = main(["dataset", "import", "vardy", str(src), "--out", str(tmp_path / "out")])
    assert code == 2 and "refusing to overwrite" in capsys.readouterr().err
    assert (tmp_path / "out" / "keep.txt").read_text() == "mine"


def test_import_then_evaluate_through_the_cli(tmp_path, capsys):
    """A 96 x 24 moeller-db import: dataset info / verify accept it, fleer-pose runs on it."""
    import yaml

    from vpr.evaluation.config import EXPERIMENT_DIR

    write_moeller(tmp_path / "src", nx=3, ny=3)
    ds = tmp_path / "ds"
    assert main(["dataset", "import", "moeller-db", str(tmp_path / "src"), "--out", str(ds),
                 "--spacing", str(SPACING), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["images"] == 18 and summary["format"] == "moeller-db-96x24"
    assert main(["dataset", "verify", str(ds)]) == 0
    assert main(["dataset", "info", str(ds)]) == 0
    assert "imported from moeller-db" in capsys.readouterr().out
    raw = yaml.safe_load((EXPERIMENT_DIR / "fleer-pose.yaml").read_text())
    raw["methods"] = [m for m in raw["methods"] if m["name"] in ("minwarping", "compass")]
    raw["pose"].update(same_pairs=10, cross_pairs=10, runtime_pairs=1, min_bin_count=2)
    exp = tmp_path / "pose.yaml"
    exp.write_text(yaml.safe_dump(raw))
    assert main(["evaluate", str(exp), "--dataset", str(ds), "--out", str(tmp_path / "rep"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    # same illumination, aligned images: the orientation is found (the geometry is the import's)
    assert doc["minwarping"]["same_orientation_median_deg"] < 5.0
    assert doc["compass"]["same_orientation_median_deg"] < 5.0
    export = tmp_path / "again"
    assert main(["dataset", "export", "moeller-db", str(ds), "--out", str(export), "--suffix", "x"]) == 0
    assert sorted(p.name for p in export.iterdir()) == sorted(["labdayx", "labnightx", "lab_x.db"])


@pytest.mark.parametrize("layout,write", [("vardy", write_vardy), ("bob-grid", write_bob),
                                          ("folder", write_folder)])
def test_row_geometry_required(tmp_path, capsys, layout, write):
    write(tmp_path / "src")
    _fails(tmp_path, [layout, str(tmp_path / "src"), "--spacing", "0.1", "--horizon", "3"], capsys,
           f"{layout}: --vert-res RAD_PER_ROW is required")
