"""The feature methods in ``panonav evaluate`` on a tiny rendered dataset with fisheye images."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from sim.capture.engine import generate
from sim.capture.spec import validate_spec
from vpr.evaluation.config import MethodConfig
from vpr.evaluation.data import open_images
from vpr.evaluation.methods import build_method, method_kinds
from vpr.evaluation.runner import evaluate

SPEC = {"name": "tiny-features", "seed": 3, "formats": ["pano288", "fisheye"], "headings_deg": [0, 90],
        "settings": [{"name": "lab", "split": "test",
                      "grid": {"layout": "square", "spacing": 0.15, "nx": 3, "ny": 2},
                      "variants": ["day", "night"],
                      "tilt": {"of": ["day"], "axes": ["x"], "angles_deg": [3]}}]}


@pytest.fixture(scope="module")
def fisheye_ds(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("feat") / "ds"
    generate(validate_spec(SPEC, "tiny-features"), out, workers=1, progress=False)
    return out


def test_presets_are_registered() -> None:
    kinds = set(method_kinds())
    assert {"features", "orb500-2pt", "orb1500-2pt", "sift-2pt", "sift-5pt", "brisk-2pt", "akaze-2pt",
            "surf-2pt", "aliked-lg-5pt"} <= kinds


@pytest.mark.slow
def test_pose_experiment_with_feature_methods(fisheye_ds: Path, tmp_path: Path) -> None:
    exp = {"name": "pose-features", "protocol": "pose", "seed": 0, "format": "pano288",
           "methods": [{"name": "minwarping-compass", "method": "minwarping", "params": {"preset": "fleer"}},
                       {"name": "orb500-2pt", "method": "orb500-2pt"},
                       {"name": "sift-2pt", "method": "sift-2pt"},
                       {"name": "sift-5pt", "method": "sift-5pt"},
                       {"name": "brisk-2pt", "method": "brisk-2pt"},
                       {"name": "akaze-2pt", "method": "akaze-2pt"}],
           "pose": {"same_pairs": 12, "cross_pairs": 12, "day": "day", "night": "night", "bin_width": 0.1,
                    "min_bin_count": 2, "min_bearing_distance": 0.05, "runtime_pairs": 3}}
    path = tmp_path / "exp.yaml"
    path.write_text(yaml.safe_dump(exp))
    doc = evaluate(path, fisheye_ds, tmp_path / "report", progress=False)
    assert set(doc["methods"]) == {"minwarping-compass", "orb500-2pt", "sift-2pt", "sift-5pt", "brisk-2pt",
                                   "akaze-2pt"}
    sift = doc["methods"]["sift-2pt"]
    assert sift["same_orientation_count"] == 3 * 12   # day, night, tilted day: failures included
    assert 0.0 <= sift["same_orientation_median_deg"] <= 180.0
    report = (tmp_path / "report" / "report.md").read_text()
    for text in ("Sparse-feature baselines (paper 001)", "Table 1 layout, feature methods",
                 "Table 3 layout", "Upright vs tilted databases", "Table 10 layout",
                 "SIFT two-point is robust under day/night", "paper 001 Table 1",
                 "SIFT features per image here (paper 1579)",
                 "tilted databases: one fixed tilt shared by both views",
                 "Upright databases only: the pairs within lab/day-tiltx-p3 are in the tilt table"):
        assert text in report, text
    table1 = report.split("### Table 1 layout, feature methods (same)")[1].split("###")[0]
    sift_row = next(line for line in table1.splitlines() if line.startswith("| sift-2pt |"))
    assert sift_row.split("|")[9].strip() == str(2 * 12)   # pairs: day and night, not the tilted one
    # the day/night findings compare with Table 1's upright baseline, not with the tilted pairs too
    finding = next(line for line in report.splitlines() if line.startswith("| SIFT two-point is robust"))
    assert f"sift-2pt bearing median {sift_row.split('|')[6].strip()} deg upright databases" in finding
    for name in ("brisk-2pt", "akaze-2pt"):  # OpenCV < 5 (pinned) has them: a row in each table
        rows = [line for line in report.splitlines() if line.startswith(f"| {name} |")]
        assert len(rows) >= 4, (name, rows)   # Table 1, Table 13, Table 3, Table 10 layouts
    res = json.loads((tmp_path / "report" / "results.json").read_text())
    assert res["methods"]["orb500-2pt"]["cross_bearing_count"] >= 1
    for name in ("brisk-2pt", "akaze-2pt"):
        assert res["methods"][name]["same_orientation_count"] == 3 * 12
        assert res["methods"][name]["same_bearing_median_deg"] < 90.0   # estimates, not all failures


def test_fisheye_method_skipped_without_fisheye_images(fisheye_ds: Path, tmp_path: Path, capsys) -> None:
    """Only pano288: the runner leaves the method out with a message instead of failing."""
    import shutil

    from vpr.data.dataset import open_dataset

    ds = tmp_path / "pano-only"
    shutil.copytree(fisheye_ds, ds)
    meta = json.loads((ds / "metadata.json").read_text())
    meta["formats"].pop("fisheye")
    (ds / "metadata.json").write_text(json.dumps(meta))
    import csv

    rows = list(csv.DictReader(open(ds / "index.csv")))
    with open(ds / "index.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(r for r in rows if r["format"] != "fisheye")
    (ds / "index.parquet").unlink()
    assert "fisheye" not in open_dataset(ds).formats
    exp = {"name": "pose-features", "protocol": "pose", "seed": 0, "format": "pano288",
           "methods": [{"name": "compass", "method": "compass"},
                       {"name": "orb500-2pt", "method": "orb500-2pt"}],
           "pose": {"same_pairs": 4, "cross_pairs": 4, "runtime_pairs": 1, "min_bin_count": 1}}
    path = tmp_path / "exp.yaml"
    path.write_text(yaml.safe_dump(exp))
    doc = evaluate(path, ds, tmp_path / "report", progress=False)
    assert set(doc["methods"]) == {"compass"}
    assert "orb500-2pt' skipped" in capsys.readouterr().err


def test_bad_images_give_failures_not_exceptions(fisheye_ds: Path) -> None:
    images = open_images(fisheye_ds, "pano288")
    m = build_method(MethodConfig("sift-2pt", "sift-2pt", {}), images.fmt)
    m.prepare(images.dataset.metadata)
    fish = images.aligned("fisheye")
    a = fish.load(0)
    for bad in (np.zeros((50, 50, 3), np.uint8), np.full_like(a, 40)):
        r = m.estimate(a, bad)
        assert r.failed and np.isnan(r.psi)
    ok = m.estimate(a, fish.load(1))
    assert np.isfinite(ok.psi) or ok.failed
    assert sum(m.report_extras()["failures"].values()) >= 2
    with pytest.raises(ValueError, match="unknown parameter"):
        build_method(MethodConfig("x", "sift-2pt", {"nfeatures": 3}), images.fmt)
    with pytest.raises(ValueError, match="params.input"):
        build_method(MethodConfig("x", "sift-2pt", {"input": "cube"}), images.fmt)


def test_timed_estimates_run_on_one_core() -> None:
    import cv2
    from threadpoolctl import threadpool_info

    from vpr.features.evaluation import one_core

    before = cv2.getNumThreads()
    with one_core():
        assert cv2.getNumThreads() == 1
        assert all(p["num_threads"] == 1 for p in threadpool_info() if p["user_api"] == "blas")
    assert cv2.getNumThreads() == before


def test_day_night_pairs_leave_out_the_tilted_day_copy(fisheye_ds: Path) -> None:
    # the tilted variant is lit like 'day' (illumination label day); the variant named 'day' wins
    from vpr.evaluation.config import PoseProtocol
    from vpr.evaluation.pose import sample_pairs

    images = open_images(fisheye_ds, "pano288")
    sets = sample_pairs(images, PoseProtocol(same_pairs=4, cross_pairs=4), seed=0)
    assert {str(p.database) for p in sets if p.kind == "cross"} == {"lab/day+night"}
    assert {str(p.database) for p in sets if p.kind == "same"} == {"lab/day", "lab/night", "lab/day-tiltx-p3"}
