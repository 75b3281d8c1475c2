"""Export a synthetic panonav dataset to moeller-db and import it back: exact, and it evaluates alike."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from evaluation_data import pose_spec, write_dataset

from vpr.data.dataset import open_dataset
from vpr.data.importers import ImportOptions, export_dataset, import_dataset
from vpr.data.importers.moeller_db import parse_db_line
from vpr.evaluation.config import load_experiment
from vpr.evaluation.data import open_images
from vpr.evaluation.methods import build_method
from vpr.evaluation.pose import evaluate_pose
from vpr.evaluation.vpr import evaluate_vpr


@pytest.fixture(scope="module")
def original(tmp_path_factory) -> Path:
    """A dataset written by the real dataset writer: 2 settings x day/night, 4 x 3 nodes, pano288."""
    spec = pose_spec()
    spec["headings_deg"] = [0]
    return write_dataset(tmp_path_factory.mktemp("orig") / "ds", spec)


@pytest.fixture(scope="module")
def round_trip(original, tmp_path_factory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("rt")
    dbs = export_dataset("moeller-db", original, root / "mdb")
    assert [p.name for p in dbs] == ["lab_unf.db", "office_unf.db"]
    import_dataset("moeller-db", root / "mdb", root / "back", ImportOptions(spacing=0.15))
    return root / "mdb", root / "back"


def test_export_writes_the_layout(original, round_trip):
    mdb, _ = round_trip
    w, xmin, xmax, ymin, ymax, vert_res, horizon = parse_db_line(mdb / "lab_unf.db")
    assert (w, xmin, xmax, ymin, ymax) == (288, 0, 3, 0, 2)
    assert vert_res == pytest.approx(np.deg2rad(75.0 / 47.0)) and horizon == pytest.approx(47.0)
    names = sorted(p.name for p in (mdb / "labnightunf").iterdir())
    assert names == sorted(f"cv_{x}_{y}_bw0.pgm" for x in range(4) for y in range(3))
    assert (mdb / "labnightunf" / "cv_0_0_bw0.pgm").read_bytes().startswith(b"P5\n288 48\n255\n")


def test_round_trip_is_exact(original, round_trip):
    _, back = round_trip
    a, b = open_dataset(original), open_dataset(back)
    assert b.formats == ["pano288"]  # the pano288 geometry is recognised
    for col in ("setting", "variant", "ix", "iy", "heading", "x", "y", "yaw", "tilt_x", "tilt_y",
                "format", "path", "sha256"):
        assert np.array_equal(a.index[col], b.index[col]), col
    assert (original / "index.csv").read_bytes() == (back / "index.csv").read_bytes()
    for r in range(len(a)):
        assert np.array_equal(a.image(r), b.image(r))
    for s in a.settings:
        assert {k: a.grid(s)[k] for k in ("layout", "spacing", "nx", "ny")} == b.grid(s)
        assert a.metadata["settings"][s]["origin"] == b.metadata["settings"][s]["origin"]
        assert [v.name for v in a.variants(s)] == [v.name for v in b.variants(s)]


def _methods(images, names):
    return [build_method(m, images.fmt) for m in load_experiment(names[0]).methods if m.name in names[1:]]


def test_evaluation_on_the_import_equals_the_original(original, round_trip):
    """fleer-pose and offermann-vpr (small samples) give the same numbers on both datasets."""
    _, back = round_trip
    pose = load_experiment("fleer-pose").pose
    pose = dataclasses.replace(pose, same_pairs=12, cross_pairs=12, runtime_pairs=1, min_bin_count=2)
    runs = []
    for root in (original, back):
        images = open_images(root, "auto")
        runs.append(evaluate_pose(images, _methods(images, ["fleer-pose", "minwarping", "compass"]), pose,
                                  seed=0, progress=False))
    a, b = runs
    assert set(a.runs["minwarping"]) == {"same", "cross"} and a.runs["minwarping"]["same"].psi.size == 4 * 12
    for m in a.runs:
        for kind, run in a.runs[m].items():
            other = b.runs[m][kind]
            for name in ("snapshot", "current", "alpha", "psi", "distance_est", "bearing_error",
                         "orientation_error"):
                np.testing.assert_array_equal(getattr(run, name), getattr(other, name), err_msg=f"{m} {name}")
    vpr = dataclasses.replace(load_experiment("offermann-vpr").vpr, subsampling=(1,), max_pairs_per_setting=1)
    res = []
    for root in (original, back):
        images = open_images(root, "auto")
        methods = _methods(images, ["offermann-vpr", "compass-ef"])
        res.append(evaluate_vpr(images, methods, vpr, progress=False))
    assert set(res[0].auc["compass-ef"]) == {"illumination"}
    assert res[0].auc == res[1].auc
    assert json.dumps(res[0].recall, default=list) == json.dumps(res[1].recall, default=list)


def test_export_refuses_what_the_layout_cannot_hold(tmp_path):
    spec = pose_spec(nx=2, ny=2)
    ds = write_dataset(tmp_path / "two-headings", spec)  # headings 0 and 180
    with pytest.raises(ValueError, match=r"several headings \[0, 180\].*--heading"):
        export_dataset("moeller-db", ds, tmp_path / "x")
    assert not (tmp_path / "x").exists()
    export_dataset("moeller-db", ds, tmp_path / "h180", heading=180)
    assert parse_db_line(tmp_path / "h180" / "office_unf.db")[:5] == (288, 0, 1, 0, 1)
    with pytest.raises(ValueError, match="unknown export layout 'vardy'"):
        export_dataset("vardy", ds, tmp_path / "y")
