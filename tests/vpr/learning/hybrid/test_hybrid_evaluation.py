"""Evaluation plug-ins: hybrid runs and the retrieval network as registered methods."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hybrid_data import tiny_hybrid_config, write_training_dataset

import vpr.learning.hybrid.evaluation  # noqa: F401  (registers the plug-ins)
from vpr.evaluation.config import MethodConfig
from vpr.evaluation.data import open_images
from vpr.evaluation.methods import build_method, build_retrieval, method_kinds, retrieval_kinds
from vpr.learning.hybrid.train import train_hybrid
from vpr.learning.retrieval.model import MODEL_DEFAULTS, RetrievalModel
from vpr.learning.runs import atomic_save


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    root = tmp_path_factory.mktemp("eval")
    data = write_training_dataset(root / "data")
    train_hybrid(tiny_hybrid_config("compass", epochs=1, batches=1), data, root / "vc", progress=False)
    torch.manual_seed(0)
    ret = RetrievalModel("resnet18")
    atomic_save(
        {
            "kind": "retrieval",
            "epoch": 1,
            "config": {"model": dict(MODEL_DEFAULTS)},
            "model": ret.state_dict(),
        },
        root / "ret" / "best.pt",
    )
    return data, root


def test_registered_kinds():
    assert {"hybrid-vc", "hybrid-mw", "hybrid-mw-rpe", "cosplace"} <= set(method_kinds())
    assert "cosplace" in retrieval_kinds()


def test_hybrid_method_distances_and_pose(setup):
    data, root = setup
    images = open_images(data)
    m = build_method(MethodConfig("hvc", "hybrid-vc", {"run": str(root / "vc")}), images.fmt)
    maps = images.stack(np.arange(5))
    d = m.distances(images.load(7), maps)
    assert d.shape == (5,) and np.all((d >= 0) & (d <= 1))
    torch_m = build_method(
        MethodConfig("hvc", "hybrid-vc", {"run": str(root / "vc"), "backend": "torch"}), images.fmt
    )
    np.testing.assert_allclose(torch_m.distances(images.load(7), maps), d, atol=6e-3)
    est = m.estimate(maps[0], maps[1])
    assert np.isnan(est.alpha) and -np.pi <= est.psi < np.pi


def test_hybrid_method_errors(setup):
    data, root = setup
    fmt = open_images(data).fmt
    with pytest.raises(ValueError, match="needs minwarping / 'triplet'"):
        build_method(MethodConfig("h", "hybrid-mw", {"run": str(root / "vc")}), fmt)
    with pytest.raises(ValueError, match="params.run .* is required"):
        build_method(MethodConfig("h", "hybrid-vc", {}), fmt)
    with pytest.raises(ValueError, match="unknown parameter\\(s\\) \\['runn'\\]"):
        build_method(MethodConfig("h", "hybrid-vc", {"runn": 1}), fmt)


def test_cosplace_retrieval_and_method(setup):
    data, root = setup
    images = open_images(data)
    r = build_retrieval(MethodConfig("cosplace", "cosplace", {"run": str(root / "ret")}), images.fmt)
    sim = r.similarity(images.stack(np.arange(3)), images.stack(np.arange(6)))
    assert sim.shape == (3, 6) and np.all(sim <= 1 + 1e-5)
    m = build_method(
        MethodConfig("cp", "cosplace", {"run": str(root / "ret"), "circular": False}), images.fmt
    )
    d = m.distances(images.load(0), images.stack(np.arange(4)))
    assert d.shape == (4,) and d[0] == pytest.approx(0.0, abs=1e-5)
    with pytest.raises(ValueError, match="exactly one of params.run"):
        build_retrieval(MethodConfig("c", "cosplace", {}), images.fmt)


def test_report_figures(setup, tmp_path):
    from vpr.learning.hybrid.figures import preprocessing_figure, retrieval_recall_figure

    data, root = setup
    info = preprocessing_figure(data, {"hybrid VC": root / "vc"}, tmp_path / "pre.png", split="validation")
    assert info["rows"] == ["raw", "edge filter", "hybrid VC"] and len(info["variants"]) == 2
    assert (tmp_path / "pre.png").stat().st_size > 1000
    two = preprocessing_figure(data, {"vc": root / "vc"}, tmp_path / "p2.png", split="validation",
                               variants=info["variants"][::-1])  # fmt: skip
    assert two["variants"] == info["variants"][::-1]
    with pytest.raises(ValueError, match="not in setting"):
        preprocessing_figure(data, {"vc": root / "vc"}, tmp_path / "p3.png", split="validation",
                             variants=["no-such-variant"])  # fmt: skip
    rec = retrieval_recall_figure(data, root / "ret", tmp_path / "rec.png", max_k=16)
    assert len(rec["circular padding"]) == 16 and rec["circular padding"][-1] == pytest.approx(1.0)
    assert (tmp_path / "rec.png").is_file()


def _tiny_vpr_experiment(name: str, methods: list[dict], retrieval: dict | None = None):
    from vpr.evaluation.config import parse_experiment

    vpr = {"split": "validation", "subsampling": [1], "max_pairs_per_setting": 1, "n_thresholds": 20}
    if retrieval is not None:
        vpr.update(retrieval=retrieval, retrieval_k=10)
    return parse_experiment({"name": name, "protocol": "vpr", "methods": methods, "vpr": vpr})


def test_hybrid_report_has_paper_figures(setup, tmp_path):
    """Fig. 13-15 and 16/18 analogues and the hybrid-vs-baseline table in the report of a hybrid run."""
    from vpr.evaluation import evaluate

    data, root = setup
    cfg = _tiny_vpr_experiment(
        "tiny-hybrid-report",
        [
            {"name": "compass-ef", "method": "compass", "params": {"edge_filter": True}},
            {"name": "hybrid-vc", "method": "hybrid-vc", "params": {"run": str(root / "vc")}},
        ],
        {"name": "cosplace", "method": "cosplace", "params": {"run": str(root / "ret")}},
    )
    out = tmp_path / "report"
    evaluate(cfg, data, out, progress=False)
    md = (out / "report.md").read_text(encoding="utf-8")
    for png in ("retrieval_recall.png", "preprocessing.png"):
        assert (out / png).stat().st_size > 1000
        assert f"]({png})" in md
    assert "Fig. 13-15 analogue" in md and "paper 000 Fig. 16 and 18" in md
    assert "Only one kind of retrieval network is available" in md and "trained from scratch" in md
    assert "| difference (hybrid-vc - compass-ef) | 20cm |" in md


def test_plain_report_imports_no_torch(setup, tmp_path):
    """An experiment of built-in methods only imports neither torch nor vpr.learning.hybrid."""
    import json
    import subprocess
    import sys

    data, _ = setup
    code = (
        "import json, sys\n"
        "from vpr.evaluation import evaluate\n"
        "from vpr.evaluation.config import parse_experiment\n"
        f"cfg = parse_experiment(json.loads({json.dumps(json.dumps(_plain_cfg()))}))\n"
        f"evaluate(cfg, {str(data)!r}, {str(tmp_path / 'r')!r}, progress=False)\n"
        "print(json.dumps(sorted(m for m in sys.modules\n"
        "                        if m == 'torch' or m.startswith('vpr.learning.hybrid'))))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout.strip().splitlines()[-1]) == []
    md = (tmp_path / "r" / "report.md").read_text(encoding="utf-8")
    assert "Fig. 13-15" not in md and "preprocessing.png" not in md


def _plain_cfg() -> dict:
    return {
        "name": "tiny-plain",
        "protocol": "vpr",
        "methods": [{"name": "compass-ef", "method": "compass", "params": {"edge_filter": True}}],
        "vpr": {"split": "validation", "subsampling": [1], "max_pairs_per_setting": 1, "n_thresholds": 20},
    }


def test_hybrid_table_groups_seed_runs_and_gives_difference_intervals(setup, tmp_path):
    """Issue 18: runs of one model (a ``group``) are one row (their mean), and the difference to the
    baseline carries its paired bootstrap interval."""
    import re

    from vpr.evaluation import evaluate

    data, root = setup
    run = str(root / "vc")
    cfg = _tiny_vpr_experiment(
        "tiny-hybrid-groups",
        [
            {"name": "compass-ef", "method": "compass", "params": {"edge_filter": True}},
            {"name": "hybrid-vc-s0", "method": "hybrid-vc", "group": "hybrid-vc", "params": {"run": run}},
            {"name": "hybrid-vc-s1", "method": "hybrid-vc", "group": "hybrid-vc", "params": {"run": run}},
        ],
        {"name": "exhaustive", "method": "exhaustive"},
    )
    out = tmp_path / "report"
    evaluate(cfg, data, out, progress=False)
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "| hybrid-vc (mean of 2 runs) | 20cm |" in md
    head = "| difference (hybrid-vc - compass-ef) | 20cm |"
    row = next(line for line in md.splitlines() if line.startswith(head))
    cells = re.findall(r"(-?\d\.\d\d) \[(-?\d\.\d\d), (-?\d\.\d\d)\]", row)
    assert cells, row
    for _, low, high in cells:
        assert float(low) <= float(high)
    assert "hybrid-vc (2 runs)" in md  # the intervals section too


def test_rpe_hybrid_in_the_pose_protocol(setup, tmp_path):
    """Issue 18's RPE line: a pose-trained hybrid MinWarping (two runs, one group) against MinWarping
    with edge filter on the same pairs of one split: the pose report with intervals and differences
    and the Fig. 16/18 analogue (no VPR table, which needs the VPR protocol's results)."""
    from vpr.evaluation import evaluate
    from vpr.evaluation.config import parse_experiment

    data, root = setup
    cfg = tiny_hybrid_config("minwarping", epochs=1, batches=1, fine_search=False)
    cfg.update(objective="pose",
               pose={"pairs": 2, "max_node_distance": 2.0, "temperature": 1.0, "min_bearing_distance": 0.05})
    train_hybrid(cfg, data, root / "rpe", progress=False)
    exp = parse_experiment({
        "name": "tiny-rpe", "protocol": "pose",
        "methods": [{"name": "minwarping-ef", "method": "minwarping", "params": {"edge_filter": True}},
                    *({"name": f"rpe-{k}", "method": "hybrid-mw-rpe", "group": "rpe",
                       "params": {"run": str(root / "rpe")}} for k in "ab")],
        "pose": {"split": "validation", "day": "day", "night": "night", "same_pairs": 8, "cross_pairs": 8,
                 "runtime_pairs": 2, "min_bin_count": 2, "bootstrap": 20, "baseline": "minwarping-ef"}})
    out = tmp_path / "report"
    doc = evaluate(exp, data, out, progress=False)
    assert doc["baseline"] == "minwarping-ef" and set(doc["differences"]) == {"rpe"}
    assert set(doc["databases"]["minwarping-ef"]["same"]) == {"val-a/day", "val-a/night"}  # one split
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "| rpe (2 runs) - minwarping-ef |" in md and "paper 000 Fig. 16 and 18" in md
    assert "Fig. 17 layout" not in md
    assert (out / "preprocessing.png").stat().st_size > 1000
