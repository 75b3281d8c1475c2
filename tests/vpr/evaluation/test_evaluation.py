"""``panonav evaluate`` end to end on tiny datasets written through the real dataset writer."""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from evaluation_data import pose_spec, vpr_spec, write_dataset

from vpr.evaluation import cli as evaluation_cli
from vpr.evaluation.config import EXPERIMENT_DIR, PoseProtocol, load_experiment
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
    # per-database breakdown: every database of each kind, counts adding up to the pooled count
    assert "Per database: same database" in report and "Per database: day/night" in report
    with open(out / "pose_errors_by_database.csv", newline="") as f:
        per_db = [r for r in csv.DictReader(f)
                  if r["method"] == "minwarping" and r["quantity"] == "orientation"]
    same = {r["database"]: int(r["count"]) for r in per_db if r["kind"] == "same"}
    assert len(same) == 4 and sum(same.values()) == doc["minwarping"]["same_orientation_count"]
    cross = {r["database"]: int(r["count"]) for r in per_db if r["kind"] == "cross"}
    assert len(cross) == 2 and sum(cross.values()) == doc["minwarping"]["cross_orientation_count"]
    medians = [float(r["median_deg"]) for r in per_db]
    assert all(0.0 <= m <= 180.0 for m in medians)
    results = json.loads((out / "results.json").read_text())
    assert set(results["findings"]) >= {"errors_grow_with_distance", "daynight_mean_far_above_median"}
    # runtime ratios against the in-run reference: paper 001's configuration (preset fleer), not
    # the first MinWarping entry of the experiment
    rt = results["runtimes"]
    assert rt["reference"] == "minwarping-compass" and rt["reference_ms"] > 0
    assert set(rt["methods"]) == set(doc)
    assert rt["methods"]["minwarping-compass"]["x_reference"] == pytest.approx(1.0, abs=1e-3)
    assert all(r["median_ms"] > 0 and r["p95_ms"] >= r["median_ms"] for r in rt["methods"].values())
    from rich.console import Console

    console = Console(file=io.StringIO(), width=200)
    for table in evaluation_cli._runtime_table(results):
        console.print(table)
    printed = console.file.getvalue()
    assert "in-run" in printed and "x reference" in printed
    row = next(line for line in printed.splitlines() if line.startswith("│ minwarping-compass "))
    assert "1.00" in row


def test_pose_intervals_groups_differences_and_determinism(pose_ds, tmp_path, capsys):
    """Issue 18: pose errors of a group of runs (mean over members) with bootstrap intervals over
    pairs, and paired differences against the baseline, in the report, CSVs and results.json."""
    methods = [{"name": "compass", "method": "compass"},
               {"name": "mw-ef", "method": "minwarping", "params": {"edge_filter": True}},
               {"name": "mw-a", "method": "minwarping", "group": "mw", "params": {"n_alpha": 48}},
               {"name": "mw-b", "method": "minwarping", "group": "mw", "params": {"n_alpha": 32}}]
    common = dict(methods=methods, same_pairs=20, cross_pairs=20, runtime_pairs=2, min_bin_count=3,
                  bootstrap=50, baseline="mw-ef")
    exp = _experiment(tmp_path, "fleer-pose", "pose", **common)
    out = tmp_path / "r1"
    _run_cli(["evaluate", str(exp), "--dataset", str(pose_ds), "--out", str(out), "--json"], capsys)
    results = json.loads((out / "results.json").read_text())
    assert results["baseline"] == "mw-ef"
    with open(out / "pose_errors.csv", newline="") as f:
        errors = {(r["method"], r["kind"], r["quantity"]): float(r["median_deg"] or "nan")
                  for r in csv.DictReader(f)}
    with open(out / "pose_intervals.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert {r["group"] for r in rows} == {"compass", "mw-ef", "mw"}
    for kind in ("same", "cross"):
        for q in ("orientation", "bearing"):
            got = next(r for r in rows
                       if r["group"] == "mw" and r["kind"] == kind and r["metric"] == f"{q}_median")
            members = [errors[("mw-a", kind, q)], errors[("mw-b", kind, q)]]
            assert float(got["value_deg"]) == pytest.approx(np.mean(members), abs=1e-6)
            assert float(got["member_min_deg"]) == pytest.approx(min(members), abs=1e-6)
            assert float(got["low_deg"]) <= float(got["high_deg"]) and got["replicates"] == "50"
    assert not any(r["group"] == "compass" and r["metric"].startswith("bearing") for r in rows)  # no bearing
    with open(out / "pose_differences.csv", newline="") as f:
        diffs = list(csv.DictReader(f))
    assert {d["group"] for d in diffs} == {"compass", "mw"} and {d["baseline"] for d in diffs} == {"mw-ef"}
    assert {d["verdict"] for d in diffs} <= {"lower", "higher", "not separated"}
    d = results["differences"]["mw"]["cross"]["bearing_median"]
    mw = results["intervals"]["mw"]["cross"]["bearing_median"]["value"]
    base = results["intervals"]["mw-ef"]["cross"]["bearing_median"]["value"]
    assert d["difference"] == pytest.approx(mw - base, abs=2e-4) and d["low"] <= d["high"]
    report = (out / "report.md").read_text()
    assert "Confidence intervals (bootstrap over pairs, 95 %)" in report and "mw (2 runs)" in report
    assert "mw (2 runs) - mw-ef" in report
    again = tmp_path / "r2"  # same seed: the same intervals
    _run_cli(["evaluate", str(exp), "--dataset", str(pose_ds), "--out", str(again), "--json"], capsys)
    for name in ("pose_intervals.csv", "pose_differences.csv"):
        assert (out / name).read_bytes() == (again / name).read_bytes()
    off = _experiment(tmp_path, "fleer-pose", "pose", **{**common, "bootstrap": 0})
    _run_cli(["evaluate", str(off), "--dataset", str(pose_ds), "--out", str(tmp_path / "r3"), "--json"],
             capsys)
    assert not (tmp_path / "r3" / "pose_intervals.csv").exists()
    assert "Confidence intervals" not in (tmp_path / "r3" / "report.md").read_text()
    bad = _experiment(tmp_path, "fleer-pose", "pose", **{**common, "baseline": "mw-c"})
    with pytest.raises(ValueError, match="pose.baseline: 'mw-c' is not a method of the experiment; "
                                         "expected one of compass"):
        load_experiment(bad)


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
    with pytest.raises(ValueError,
                       match=f"pose.{key} 'sunday': no variant of the dataset is .*expected one of"):
        sample_pairs(images, PoseProtocol(same_pairs=5, cross_pairs=5, **{key: "sunday"}), seed=0)


def test_pose_split_and_variants_select_the_databases(vpr_ds):
    """``pose.split`` keeps one split's settings, ``pose.variants`` the ``same`` databases (a name,
    else an illumination label: the tilted copy of ``lights-on`` stays out); the cross pairs stay."""
    images = open_images(vpr_ds)
    protocol = PoseProtocol(same_pairs=6, cross_pairs=4, day="lights-on", night="night", split="test",
                            variants=("lights-on", "night"))
    sets = sample_pairs(images, protocol, seed=0)
    assert [(p.kind, p.database) for p in sets] == [
        ("same", "gantry-lab/lights-on"), ("same", "gantry-lab/night"),
        ("cross", "gantry-lab/lights-on+night")]
    every = sample_pairs(images, PoseProtocol(same_pairs=6, cross_pairs=4, day="lights-on", night="night"),
                         seed=0)
    assert {p.setting for p in every} == {"gantry-lab", "robotics-lab"}
    assert "gantry-lab/lights-on-tiltx-p5" in {p.database for p in every}
    with pytest.raises(ValueError, match="pose.split 'tset': no setting .*splits: test, validation"):
        sample_pairs(images, PoseProtocol(split="tset"), seed=0)
    with pytest.raises(ValueError, match="pose.variants: 'nigth' names no variant .*expected some of"):
        sample_pairs(images, PoseProtocol(day="lights-on", night="night", variants=("nigth",)), seed=0)
    with pytest.raises(ValueError,
                       match="pose.day 'chairs': no variant of the dataset in split 'validation'"):
        sample_pairs(images, PoseProtocol(split="validation", day="chairs", night="lights-off"), seed=0)
    with pytest.warns(UserWarning, match="pose.night 'night': .* in split 'validation'.* stay empty"):
        val = sample_pairs(images, PoseProtocol(split="validation", day="lights-on", same_pairs=3), seed=0)
    assert [p.database for p in val] == ["robotics-lab/lights-on", "robotics-lab/lights-off"]


def test_degenerate_vpr_subset_is_warned_about(vpr_ds, tmp_path, capsys):
    """A spacing whose maps hold one grid node scores PR AUC 1 by construction: the report, the
    JSON and the console say so (issue 17), and the finer spacing stays unmarked."""
    from vpr.evaluation.runner import evaluate

    exp = _experiment(tmp_path, "offermann-vpr", "vpr", subsampling=[1, 4], subsets=["illumination"],
                      max_pairs_per_setting=1,
                      methods=[{"name": "compass-ef", "method": "compass", "params": {"edge_filter": True}}])
    out = tmp_path / "r"
    doc = evaluate(exp, vpr_ds, out, progress=False)
    err = capsys.readouterr().err
    assert doc["degenerate"] == {"illumination": ["20cm"]}
    assert len(doc["warnings"]) == 1 and "'illumination' at 20 cm" in doc["warnings"][0]
    assert "single grid node" in doc["warnings"][0] and "by construction" in doc["warnings"][0]
    assert f"panonav evaluate: warning: {doc['warnings'][0]}" in err
    report = (out / "report.md").read_text()
    assert "## Warnings" in report and doc["warnings"][0] in report
    assert "1.00*" in report  # the 20 cm cell is marked, the 5 cm one is not
    assert json.loads((out / "results.json").read_text())["warnings"] == doc["warnings"]


def test_no_warning_without_degenerate_subsets(vpr_ds, tmp_path, capsys):
    from vpr.evaluation.runner import evaluate

    exp = _experiment(tmp_path, "offermann-vpr", "vpr", subsampling=[1], subsets=["illumination"],
                      max_pairs_per_setting=1,
                      methods=[{"name": "compass-ef", "method": "compass", "params": {"edge_filter": True}}])
    doc = evaluate(exp, vpr_ds, tmp_path / "r", progress=False)
    assert doc["warnings"] == [] and doc["degenerate"] == {}
    assert "warning" not in capsys.readouterr().err
    assert "## Warnings" not in (tmp_path / "r" / "report.md").read_text()


def test_single_node_pose_database_is_warned_about(tmp_path, capsys):
    """fleer-pose on databases of one grid node (two headings): every pair is at distance 0, no
    bearing is measured; the report and the console say so instead of an empty bearing column."""
    from vpr.evaluation.runner import evaluate

    ds = write_dataset(tmp_path / "one", pose_spec(nx=1, ny=1))
    exp = _experiment(tmp_path, "fleer-pose", "pose", same_pairs=2, cross_pairs=2, runtime_pairs=1,
                      min_bin_count=1)
    doc = evaluate(exp, ds, tmp_path / "r", progress=False)
    err = capsys.readouterr().err
    same = [w for w in doc["warnings"] if "(same pairs)" in w]
    assert len(same) == 4 and all("single grid node" in w and "no bearing error" in w for w in same)
    assert all(f"panonav evaluate: warning: {w}" in err for w in doc["warnings"])
    assert "## Warnings" in (tmp_path / "r" / "report.md").read_text()


def test_summary_tables_keep_method_names_off_a_terminal(vpr_ds, tmp_path, capsys):
    """Piped output (not a terminal): rich's 80 columns used to cut long method names."""
    name = "minwarping-edge-filtered-with-a-long-descriptive-name"
    exp = _experiment(tmp_path, "offermann-vpr", "vpr", subsampling=[1], max_pairs_per_setting=1,
                      methods=[{"name": name, "method": "compass", "params": {"edge_filter": True}},
                               {"name": "compass-raw", "method": "compass",
                                "params": {"edge_filter": False}}])
    parser = argparse.ArgumentParser(prog="panonav")
    evaluation_cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["evaluate", str(exp), "--dataset", str(vpr_ds), "--out", str(tmp_path / "r")])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert name in out and "rearranged-constant" in out and "…" not in out


def test_pr_auc_heatmap_title_is_not_clipped(tmp_path):
    """A narrow heat map (one subset, three spacings) used to cut its title at the right edge."""
    import cv2

    from vpr.evaluation.plots import plot_auc_heatmap

    values = np.array([[0.9, 0.8, 1.0], [0.7, 0.6, 1.0]])
    png = plot_auc_heatmap(values, ["compass-ef", "minwarping-raw"], ["10cm", "20cm", "40cm"],
                           ["illumination"], "offermann-vpr: PR AUC (Fig. 17 layout)", tmp_path / "h.png")
    img = cv2.imread(str(png), cv2.IMREAD_GRAYSCALE)
    band = img[: int(0.12 * img.shape[0])]  # the title's rows, above the spacing labels
    dark = np.flatnonzero((band < 128).any(axis=0))
    assert dark.size > 50  # the title is drawn
    assert dark.min() >= 4 and dark.max() <= img.shape[1] - 5  # and ends inside the image


def _intervals(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_vpr_bootstrap_intervals_groups_and_determinism(vpr_ds, tmp_path):
    from vpr.evaluation.runner import evaluate

    ef = {"method": "compass", "params": {"edge_filter": True}, "group": "compass-ef"}
    methods = [{"name": "compass-ef-a", **ef}, {"name": "compass-ef-b", **ef},
               {"name": "mean-grey", "method": "test-mean-grey"}]
    exp = _experiment(tmp_path, "offermann-vpr", "vpr", subsampling=[1], max_pairs_per_setting=1,
                      methods=methods, bootstrap=40)
    evaluate(exp, vpr_ds, tmp_path / "a", progress=False)
    evaluate(exp, vpr_ds, tmp_path / "b", progress=False)
    rows = _intervals(tmp_path / "a" / "intervals.csv")
    assert (tmp_path / "a" / "intervals.csv").read_bytes() == (tmp_path / "b" / "intervals.csv").read_bytes()
    groups = {r["group"] for r in rows}
    assert groups == {"compass-ef", "mean-grey"}
    by = {(r["group"], r["subset"], r["metric"]): r for r in rows}
    with open(tmp_path / "a" / "pr_auc.csv", newline="") as fh:
        auc = {(r["method"], r["subset"]): float(r["pr_auc"]) for r in csv.DictReader(fh)}
    for (group, subset, metric), r in by.items():
        assert int(r["replicates"]) == 40
        assert float(r["low"]) <= float(r["high"])
        if group == "compass-ef":
            assert r["members"] == "compass-ef-a compass-ef-b"
            # two runs of the same method: the mean is the method's value, no spread
            assert float(r["member_min"]) == float(r["member_max"]) == float(r["value"])
        if metric == "pr_auc":
            member = "compass-ef-a" if group == "compass-ef" else group
            assert float(r["value"]) == pytest.approx(auc[(member, subset)])
    report = (tmp_path / "a" / "report.md").read_text()
    assert "Confidence intervals (bootstrap over queries, 95 %)" in report
    assert "compass-ef (2 runs)" in report


def test_vpr_without_bootstrap_writes_no_intervals(vpr_ds, tmp_path):
    from vpr.evaluation.runner import evaluate

    exp = _experiment(tmp_path, "offermann-vpr", "vpr", subsampling=[1], subsets=["illumination"],
                      max_pairs_per_setting=1, bootstrap=0,
                      methods=[{"name": "mean-grey", "method": "test-mean-grey"}])
    evaluate(exp, vpr_ds, tmp_path / "r", progress=False)
    assert not (tmp_path / "r" / "intervals.csv").exists()
    assert "Confidence intervals" not in (tmp_path / "r" / "report.md").read_text()
