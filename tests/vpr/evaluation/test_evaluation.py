"""``panonav evaluate`` end to end on tiny datasets written through the real dataset writer."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from evaluation_data import pose_spec, vpr_spec, write_dataset

from vpr.evaluation import cli as evaluation_cli
from vpr.evaluation.config import EXPERIMENT_DIR, PoseProtocol
from vpr.evaluation.data import open_images
from vpr.evaluation.methods import EvalMethod, Retrieval, register_method, register_retrieval
from vpr.evaluation.pose import ground_truth, sample_pairs

POSE_KEYS = ("same_bearing_median_deg", "same_bearing_p95_deg", "same_orientation_median_deg",
             "cross_bearing_median_deg", "cross_bearing_mean_deg", "cross_orientation_median_deg")


@pytest.fixture(scope="module")
def pose_ds(tmp_path_factory) -> Path:
    return write_dataset(tmp_path_factory.mktemp("pose") / "ds", pose_spec())


@pytest.fixture(scope="module")
def vpr_ds(tmp_path_factory) -> Path:
    return write_dataset(tmp_path_factory.mktemp("vpr") / "ds", vpr_spec(n=3))


def _experiment(tmp_path: Path, name: str, section: str, **overrides) -> Path:
    raw = yaml.safe_load((EXPERIMENT_DIR / f"{name}.yaml").read_text())
    methods = overrides.pop("methods", None)
    if methods is not None:
        raw["methods"] = methods
    raw[section].update(overrides)
    path = tmp_path / f"{name}-small.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def _run_cli(argv: list[str], capsys) -> dict:
    parser = argparse.ArgumentParser(prog="panonav")
    evaluation_cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    assert args.func(args) == 0
    return json.loads(capsys.readouterr().out)


def test_pose_sampling_and_ground_truth(pose_ds):
    images = open_images(pose_ds)
    sets = sample_pairs(images, PoseProtocol(same_pairs=50, cross_pairs=30), seed=3)
    assert [p.kind for p in sets] == ["same", "same", "cross"] * 2
    again = sample_pairs(images, PoseProtocol(same_pairs=50, cross_pairs=30), seed=3)
    assert all(np.array_equal(a.snapshot, b.snapshot) for a, b in zip(sets, again, strict=True))
    for p in sets:
        assert np.all(p.snapshot != p.current)
        pairs = set(zip(p.snapshot.tolist(), p.current.tolist(), strict=True))
        assert len(pairs) == p.snapshot.size  # drawn without replacement
        v_s, v_c = images["variant"][p.snapshot], images["variant"][p.current]
        if p.kind == "same":
            assert p.snapshot.size == 50 and np.all(v_s == v_c)
        else:  # both directions, always across day and night
            assert p.snapshot.size == 30 and np.all(v_s != v_c) and len(set(v_s)) == 2
    # hand case: C one node (15 cm) along +x of S, S facing +x, C facing -x -> alpha = 0, psi = pi
    s = int(np.flatnonzero((images["ix"] == 0) & (images["iy"] == 0) & (images["heading"] == 0))[0])
    c = int(np.flatnonzero((images["ix"] == 1) & (images["iy"] == 0) & (images["heading"] == 180)
                           & (images["variant"] == images["variant"][s])
                           & (images["setting"] == images["setting"][s]))[0])
    alpha, psi, dist = ground_truth(images, np.array([s]), np.array([c]))
    assert dist[0] == pytest.approx(0.15) and alpha[0] == pytest.approx(0.0)
    assert abs(psi[0]) == pytest.approx(np.pi)


def test_fleer_pose_end_to_end(pose_ds, tmp_path, capsys):
    exp = _experiment(tmp_path, "fleer-pose", "pose", same_pairs=40, cross_pairs=40, runtime_pairs=4,
                      min_bin_count=3)
    out = tmp_path / "report"
    doc = _run_cli(["evaluate", str(exp), "--dataset", str(pose_ds), "--out", str(out), "--json"], capsys)
    assert set(doc) == {"minwarping", "minwarping-compass", "minwarping-default", "compass"}
    for method, row in doc.items():
        for key in POSE_KEYS:
            assert key in row
            if method != "compass" or "orientation" in key:
                assert row[key] is not None and 0.0 <= row[key] <= 180.0
    assert doc["compass"]["same_bearing_median_deg"] is None  # no bearing from a compass
    assert doc["minwarping"]["same_orientation_count"] == 4 * 40  # four databases
    for name in ("report.md", "pose_errors.csv", "pose_errors_by_distance.csv", "runtime.csv",
                 "error_vs_distance_same.png", "error_vs_distance_cross.png",
                 "vector_field_minwarping.png", "results.json", "experiment.json"):
        assert (out / name).is_file(), name
    report = (out / "report.md").read_text()
    assert "Table 1 layout" in report and "Table 13 layout" in report and "Table 9 layout" in report
    assert "paper 001 Table 1, Min-Warping row" in report and "3.02" in report  # the paper's numbers
    assert "findings on this data" in report
    results = json.loads((out / "results.json").read_text())
    assert set(results["findings"]) >= {"errors_grow_with_distance", "daynight_mean_far_above_median"}


class _MeanGrey(EvalMethod):
    """A plug-in method: distance = |difference of mean grey values| (no code change in the runner)."""

    gives_distances = True

    def distances(self, query, maps):
        return np.abs(np.asarray(maps, np.float64).mean(axis=(1, 2)) - float(np.mean(query))) / 255.0


class _ColumnMeanRetrieval(Retrieval):
    name = "column-mean"

    def similarity(self, queries, maps):
        q = np.asarray(queries, np.float64).mean(axis=1)
        m = np.asarray(maps, np.float64).mean(axis=1)
        return -np.abs(np.sort(q, axis=1)[:, None] - np.sort(m, axis=1)[None]).mean(axis=2)


register_method("test-mean-grey")(lambda name, params, fmt: _MeanGrey(name))
register_retrieval("test-column-mean")(lambda params, fmt: _ColumnMeanRetrieval())


def test_offermann_vpr_end_to_end(vpr_ds, tmp_path, capsys):
    methods = [{"name": "compass-ef", "method": "compass", "params": {"edge_filter": True}},
               {"name": "compass-raw", "method": "compass", "params": {"edge_filter": False}},
               {"name": "mean-grey", "method": "test-mean-grey"}]
    exp = _experiment(tmp_path, "offermann-vpr", "vpr", subsampling=[1, 2], max_pairs_per_setting=1,
                      methods=methods)
    out = tmp_path / "report"
    doc = _run_cli(["evaluate", str(exp), "--dataset", str(vpr_ds), "--out", str(out), "--json"], capsys)
    assert set(doc) == {"compass-ef", "compass-raw", "mean-grey"}
    subsets = {"illumination", "tilt5-constant", "tilt5-mixed", "rearranged-constant", "rearranged-mixed"}
    for row in doc.values():
        assert set(row["pr_auc"]) == subsets
        for per in row["pr_auc"].values():
            assert set(per) == {"5cm", "10cm"}
            assert all(0.0 <= v <= 1.0 for v in per.values())
    for name in ("report.md", "pr_auc.csv", "pr_auc.png", "pr_curves_5cm.png", "pr_curves_10cm.png",
                 "similarity_illumination.png", "similarity_by_distance.csv", "results.json"):
        assert (out / name).is_file(), name
    report = (out / "report.md").read_text()
    assert "Fig. 17 layout" in report and "Fig. 19 layout" in report and "findings on this data" in report


def test_vpr_with_a_retrieval_plugin(vpr_ds, tmp_path):
    from vpr.evaluation.runner import evaluate

    exp = _experiment(tmp_path, "offermann-vpr", "vpr", subsampling=[1], subsets=["illumination"],
                      retrieval={"name": "cm", "method": "test-column-mean"}, retrieval_k=2,
                      methods=[{"name": "mean-grey", "method": "evaluation_data:mean_grey_method"}])
    doc = evaluate(exp, vpr_ds, tmp_path / "r", progress=False)
    assert set(doc["methods"]["mean-grey"]["pr_auc"]) == {"illumination"}
    assert "top 2" in (tmp_path / "r" / "report.md").read_text()


def test_missing_dataset_and_format(tmp_path, pose_ds):
    with pytest.raises(FileNotFoundError, match="no metadata.json"):
        open_images(tmp_path)
    with pytest.raises(ValueError, match="panorama formats: pano288"):
        open_images(pose_ds, "pano384")


def test_variant_pair_selection(vpr_ds):
    from vpr.evaluation.vpr import subsample_mask, variant_pairs

    images = open_images(vpr_ds)
    pairs, kinds = variant_pairs(images, "test", None, None)
    assert list(kinds) == ["illumination", "tilt5-constant", "tilt5-mixed", "rearranged-constant",
                           "rearranged-mixed"]
    assert {p.setting for p in pairs} == {"gantry-lab"}  # the validation setting is left out
    every = [p for p in pairs if p.subset == "illumination"]
    some, _ = variant_pairs(images, "test", ("illumination",), 2)
    assert some == [every[0], every[-1]]  # evenly spread, first and last
    with pytest.raises(ValueError, match="subsets present: illumination, rearranged-constant"):
        variant_pairs(images, "test", ("tilt10-mixed",), None)
    val, kinds = variant_pairs(images, "validation", None, None)
    assert list(kinds) == ["illumination"] and {p.setting for p in val} == {"robotics-lab"}
    idx = images.indices("gantry-lab", "lights-on")
    assert subsample_mask(images, idx, 1).all() and 0 < subsample_mask(images, idx, 2).sum() < idx.size


@pytest.mark.parametrize("key", ["day", "night"])
def test_day_or_night_label_matching_nothing_is_an_error(pose_ds, key):
    """Issue 17: ``pose.day: sunday`` gave an empty Table 13 without a word."""
    images = open_images(pose_ds)
    with pytest.raises(ValueError, match=f"pose.{key} 'sunday': no variant of the dataset .*expected one of"):
        sample_pairs(images, PoseProtocol(same_pairs=5, cross_pairs=5, **{key: "sunday"}), seed=0)
