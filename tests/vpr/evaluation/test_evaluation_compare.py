"""``panonav evaluate EXPERIMENT --dataset A --dataset B``: two lighting modes side by side."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest
import yaml
from evaluation_data import pose_spec, write_dataset

from vpr.evaluation.cli import register as register_evaluate
from vpr.evaluation.compare import compare_datasets, dataset_label
from vpr.evaluation.config import EXPERIMENT_DIR


@pytest.fixture(scope="module")
def two_datasets(tmp_path_factory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("cmp")
    a = write_dataset(root / "baked", {**pose_spec(3, 2), "random_yaw": True, "lighting": "baked"})
    b = write_dataset(root / "classic", {**pose_spec(3, 2), "random_yaw": True, "lighting": "classic"})
    return a, b


def _experiment(tmp_path: Path) -> Path:
    raw = yaml.safe_load((EXPERIMENT_DIR / "fleer-pose.yaml").read_text())
    raw["methods"] = raw["methods"][:1]  # minwarping
    raw["pose"].update(same_pairs=30, cross_pairs=30, runtime_pairs=2, min_bin_count=3)
    path = tmp_path / "fleer-pose-tiny.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_compare_two_lighting_modes_cli(two_datasets, tmp_path, capsys):
    a, b = two_datasets
    assert (dataset_label(a), dataset_label(b)) == ("baked", "classic")
    exp, out = _experiment(tmp_path), tmp_path / "report"
    parser = argparse.ArgumentParser(prog="panonav")
    register_evaluate(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["evaluate", str(exp), "--dataset", str(a), "--dataset", str(b),
                              "--out", str(out), "--json"])
    assert args.func(args) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"baked", "classic"}
    for label in doc:
        row = doc[label]["minwarping"]
        assert 0.0 <= row["cross_bearing_median_deg"] <= 180.0
        # continuous random yaw: orientation errors are not exact multiples of the 3.75 deg steps
        assert row["same_orientation_median_deg"] is not None
        assert (out / label / "report.md").is_file()
    md = (out / "comparison.md").read_text()
    assert "| minwarping | baked |" in md and "| minwarping | classic |" in md
    assert "| minwarping | *paper* | 1.23 | 10.52 | 86.91 | 4.02 | 13.02 | 64.85 |" in md
    assert "cross_bearing_median_deg <= 6.0" in md and ("(met)" in md or "(missed)" in md)
    assert "daynight_mean_far_above_median" in md
    saved = json.loads((out / "comparison.json").read_text())
    # per database, both datasets side by side, taken from each run's results.json
    cross_dbs = saved["runs"]["baked"]["databases"]["minwarping"]["cross"]
    assert len(cross_dbs) >= 2 and "### Per database, day/night: minwarping" in md
    for db, fig in cross_dbs.items():
        line = next(ln for ln in md.splitlines() if ln.startswith(f"| {db} |"))
        assert f"{fig['bearing_median_deg']:.2f}" in line
        classic = saved["runs"]["classic"]["databases"]["minwarping"]["cross"][db]
        assert f"{classic['bearing_median_deg']:.2f}" in line
    assert saved["datasets"] == {"baked": str(a), "classic": str(b)}


def test_compare_rejects_bad_input(two_datasets, tmp_path):
    a, b = two_datasets
    with pytest.raises(ValueError, match="at least 2 datasets"):
        compare_datasets("fleer-pose", [a], tmp_path)
    with pytest.raises(ValueError, match="one per dataset"):
        compare_datasets("fleer-pose", [a, b], tmp_path, labels=["x"])
    with pytest.raises(ValueError, match="folder-safe"):
        compare_datasets("fleer-pose", [a, b], tmp_path, labels=["x", "../y"])
    with pytest.raises(FileNotFoundError, match="metadata"):
        compare_datasets("fleer-pose", [a, tmp_path / "none"], tmp_path)


def test_vpr_comparison_layout():
    from vpr.evaluation.compare import comparison_markdown
    from vpr.evaluation.config import load_experiment

    cfg = load_experiment("offermann-vpr")
    auc = {"illumination": {"10cm": 0.5}, "rearranged": {"10cm": 0.75}}
    run = {"methods": {"minwarping-ef": {"pr_auc": auc}},
           "findings": {"illumination_harder_than_rearranged": True}}
    other = {"methods": {"minwarping-ef": {"pr_auc": {"illumination": {"10cm": 0.25}}}},
             "findings": {"illumination_harder_than_rearranged": None}}
    md = comparison_markdown(cfg, {"baked": run, "classic": other}, {"baked": "a", "classic": "b"})
    assert "| minwarping-ef | baked | 0.50 | 0.75 |" in md
    assert "| minwarping-ef | classic | 0.25 | – |" in md
    assert "| illumination_harder_than_rearranged: Illumination changes are more challenging" in md
    assert md.rstrip().endswith("| holds | undecided |")


@pytest.mark.parametrize(("spec_lighting", "modes", "want"), [
    ("classic", ["baked"], "classic"),          # the spec's mode wins
    (None, ["baked", "baked"], "baked"),         # else the settings' resolved mode
    (None, ["baked", "classic"], "mixed"),
    (None, [None], "default"),                   # datasets written before the key existed
])
def test_dataset_label_resolves_the_scene_default(tmp_path, spec_lighting, modes, want):
    settings = {f"s{i}": ({"lighting": m} if m else {}) for i, m in enumerate(modes)}
    (tmp_path / "metadata.json").write_text(json.dumps(
        {"spec": {"lighting": spec_lighting}, "settings": settings}))
    assert dataset_label(tmp_path) == want


def test_metadata_records_the_lighting_each_setting_rendered_with(two_datasets):
    a, b = two_datasets
    for path, mode in ((a, "baked"), (b, "classic")):
        meta = json.loads((path / "metadata.json").read_text())
        assert {s["lighting"] for s in meta["settings"].values()} == {mode}
