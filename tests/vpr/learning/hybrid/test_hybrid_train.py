"""Hybrid training: loss goes down, exact resume after a kill, clear errors, the CLI command."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from hybrid_data import tiny_hybrid_config, write_training_dataset

from vpr.data.formats import get_format
from vpr.evaluation.data import open_images
from vpr.learning import cli as learning_cli
from vpr.learning.hybrid.models import HybridModel
from vpr.learning.hybrid.train import (
    init_cnn,
    load_hybrid,
    recalibrate_checkpoint,
    recalibration_images,
    resolve_config,
    train_hybrid,
)
from vpr.learning.images import load_split
from vpr.learning.runs import load_config, preset_names, read_checkpoint
from vpr.learning.triplets import TripletSampler, batch_distances, triplet_loss

REPO = Path(__file__).resolve().parents[4]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    return write_training_dataset(tmp_path_factory.mktemp("hybrid-data"))


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="panonav")
    learning_cli.register(p.add_subparsers(dest="command"))
    return p


def test_sampler_follows_the_paper(dataset):
    images = load_split(dataset, "training")
    sampler = TripletSampler(images)
    batch = sampler.sample(np.random.default_rng(0))
    assert batch.query.shape == (4,) and batch.negatives.shape == (4, 2)
    for q, p, ns in zip(batch.query, batch.positive, batch.negatives, strict=True):
        assert images.setting[p] == images.setting[q] and np.allclose(images.node[p], images.node[q])
        assert images.illumination[p] != images.illumination[q]
        for n in ns:
            assert images.setting[n] == images.setting[q]
            assert np.linalg.norm(images.node[n] - images.node[q]) > 1.5


def test_tilted_positives_only_when_asked(tmp_path):
    ds = write_training_dataset(tmp_path / "tilt", variants=("day", "night", "tilt5"), nx=4, ny=3)
    images = load_split(ds, "training")
    rng = np.random.default_rng(0)
    plain = [TripletSampler(images).sample(rng) for _ in range(30)]
    assert all(images.upright[b.positive].all() and images.upright[b.query].all() for b in plain)
    mixed = [TripletSampler(images, tilted_positives=True).sample(rng) for _ in range(30)]
    pos = np.concatenate([b.positive for b in mixed])
    q = np.concatenate([b.query for b in mixed])
    assert images.upright[q].all()  # queries stay upright
    assert (~images.upright[pos]).any() and images.upright[pos].any()
    for a, b in zip(q, pos, strict=True):
        assert images.setting[a] == images.setting[b] and np.allclose(images.node[a], images.node[b])
        # an upright positive is under another illumination; a tilted one may share it
        assert not images.upright[b] or images.illumination[a] != images.illumination[b]


def test_pose_pairs_are_upright_unless_tilted_pairs(tmp_path):
    from vpr.learning.hybrid.pose_training import PosePairs

    ds = write_training_dataset(tmp_path / "tilt", variants=("day", "night", "tilt5"), nx=4, ny=3)
    images = load_split(ds, "training")
    assert (~images.upright).any()
    rng = np.random.default_rng(0)
    plain = PosePairs(images, 2.0).sample(rng, 200)
    assert images.upright[plain.snapshot].all() and images.upright[plain.current].all()
    assert (images.illumination[plain.snapshot] != images.illumination[plain.current]).any()
    mixed = PosePairs(images, 2.0, tilted=True).sample(rng, 200)
    used = np.concatenate([mixed.snapshot, mixed.current])
    assert (~images.upright[used]).any()
    for s, c in zip(mixed.snapshot, mixed.current, strict=True):
        assert images.setting[s] == images.setting[c] and s != c
        assert np.linalg.norm(images.node[s] - images.node[c]) <= 2.0 + 1e-9
    tilted_only = load_split(write_training_dataset(tmp_path / "t", variants=("tilt5",), nx=3, ny=3),
                             "training")
    with pytest.raises(ValueError, match="no upright image of the split has a partner"):
        PosePairs(tilted_only, 2.0)


def test_triplet_loss_values():
    d_pos = torch.tensor([0.1, 0.5])
    d_neg = torch.tensor([[0.2, 0.6], [0.1, 0.9]])
    # max(0, .1+.2-.2) + max(0, .1+.2-.6) + max(0, .5+.2-.1) + max(0, .5+.2-.9)
    torch.testing.assert_close(triplet_loss(d_pos, d_neg, 0.2), torch.tensor(0.1 + 0.6))
    with pytest.raises(ValueError, match="expected d_pos"):
        triplet_loss(d_pos, d_neg[0])


@pytest.mark.parametrize("method", ["compass", pytest.param("minwarping", marks=pytest.mark.slow)])
def test_loss_decreases_on_a_few_batches(dataset, method):
    torch.manual_seed(0)
    torch.set_num_threads(2)
    images = load_split(dataset, "training")
    cfg = resolve_config(tiny_hybrid_config(method, fine_search=False))
    model = HybridModel(cfg["model"], open_images(dataset).fmt)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    batch = TripletSampler(images).sample(np.random.default_rng(1))
    uniq, q, p, n = batch.unique()
    x = images.images(uniq)
    losses = []
    for _ in range(12):
        loss = triplet_loss(*batch_distances(model, x, batch, q, p, n), 0.2)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    assert min(losses[-4:]) < losses[0] - 0.05, losses


def _run_cli(args: list[str], **kw) -> subprocess.Popen:
    code = (
        "import sys; sys.argv[0] = 'panonav'; from test_hybrid_train import _main; "
        "sys.exit(_main(sys.argv[1:]))"
    )
    path = [str(Path(__file__).parent), str(REPO / "tests" / "helpers"), str(REPO)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path)}
    return subprocess.Popen([sys.executable, "-c", code, *args], env=env, cwd=REPO, **kw)


def _main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    return args.func(args)


def _losses(run: Path) -> list[float]:
    return [float(r.split(",")[2]) for r in (run / "losses.csv").read_text().splitlines()[1:]]


@pytest.mark.slow
def test_kill_and_resume_give_the_same_losses(dataset, tmp_path):
    cfg = tiny_hybrid_config("minwarping", epochs=4, batches=3)
    cfg_file = tmp_path / "tiny.yaml"
    cfg_file.write_text(yaml.safe_dump({"kind": "hybrid", **cfg}))
    full, broken = tmp_path / "full", tmp_path / "broken"
    common = [str(cfg_file), "--dataset", str(dataset), "--json"]
    assert _run_cli(["train", "hybrid", *common, "--out", str(full)], stdout=subprocess.PIPE).wait(300) == 0
    proc = _run_cli(["train", "hybrid", *common, "--out", str(broken)], stdout=subprocess.DEVNULL)
    deadline = time.time() + 300
    # last.pt is written (atomically) after each epoch's own checkpoint: once it exists, the run
    # has a resumable state, and killing it then is a kill in the middle of training.
    while not (broken / "last.pt").exists() and time.time() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait(60)
    done = read_checkpoint(broken, "hybrid")["epoch"]
    assert done < 4, "the run finished before it could be killed"
    out = _run_cli(["train", "hybrid", *common, "--out", str(broken), "--resume"], stdout=subprocess.PIPE)
    stdout, _ = out.communicate(timeout=300)
    assert out.returncode == 0
    summary = json.loads(stdout.decode().strip().splitlines()[-1])
    assert summary["epochs"] == 4 and {"val_pr_auc", "baseline_val_pr_auc", "triplets_per_s"} <= set(summary)
    assert _losses(broken) == _losses(full)
    assert (broken / "metrics.csv").is_file() and (broken / "curves.png").stat().st_size > 0


def test_train_run_files_and_json_command(dataset, tmp_path, capsys):
    cfg_file = tmp_path / "tiny.yaml"
    cfg_file.write_text(yaml.safe_dump({"kind": "hybrid", **tiny_hybrid_config("compass", epochs=1)}))
    assert (
        _main(
            [
                "train",
                "hybrid",
                str(cfg_file),
                "--dataset",
                str(dataset),
                "--out",
                str(tmp_path / "r"),
                "--json",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (
        summary["epochs"] == 1
        and 0 <= summary["val_pr_auc"] <= 1
        and 0 <= summary["baseline_val_pr_auc"] <= 1
    )
    assert summary["triplets_per_s"] > 0
    for name in (
        "config.yaml",
        "last.pt",
        "checkpoints/epoch_001.pt",
        "metrics.csv",
        "losses.csv",
        "curves.png",
    ):
        assert (tmp_path / "r" / name).is_file(), name
    model = load_hybrid(tmp_path / "r")
    assert model.method == "compass" and not model.training
    with pytest.raises(ValueError, match="already holds a training run; pass --resume"):
        train_hybrid(tiny_hybrid_config("compass", epochs=1), dataset, tmp_path / "r", progress=False)


def test_wrong_model_checkpoint_is_a_clear_error(dataset, tmp_path):
    run = tmp_path / "vc"
    train_hybrid(tiny_hybrid_config("compass", epochs=1, batches=1), dataset, run, progress=False)
    with pytest.raises(ValueError, match="checkpoint is of a different model"):
        train_hybrid(
            tiny_hybrid_config("minwarping", epochs=2, batches=1), dataset, run, resume=True, progress=False
        )
    ckpt = torch.load(run / "last.pt", weights_only=False)
    ckpt["kind"] = "retrieval"
    torch.save(ckpt, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="a 'retrieval' checkpoint, expected a 'hybrid' one"):
        load_hybrid(tmp_path / "other.pt")
    ckpt["kind"] = "hybrid"
    ckpt["model"] = {k: v for k, v in ckpt["model"].items() if not k.startswith("cnn.head")}
    torch.save(ckpt, tmp_path / "broken.pt")
    with pytest.raises(ValueError, match="missing keys \\['cnn.head.bias', 'cnn.head.weight'\\]"):
        load_hybrid(tmp_path / "broken.pt")


def test_dataset_without_illumination_variants(tmp_path):
    root = write_training_dataset(tmp_path / "one", variants=("day",))
    with pytest.raises(ValueError, match="no illumination variants for positives"):
        train_hybrid(tiny_hybrid_config("compass"), root, tmp_path / "run", progress=False)


def test_unknown_preset_and_keys():
    with pytest.raises(ValueError, match="unknown hybrid training preset 'nope'; presets: .*hybrid-vc-small"):
        load_config("nope", "hybrid")
    with pytest.raises(ValueError, match="a 'retrieval' training config, expected kind 'hybrid'"):
        load_config("retrieval-small", "hybrid")
    with pytest.raises(ValueError, match=r"config: training\.epoch: unknown key; valid keys: epochs"):
        resolve_config({"training": {"epoch": 3}})
    with pytest.raises(ValueError, match=r"training config: training\.lr: expected a number, got 'fast'"):
        resolve_config({"training": {"lr": "fast"}})
    assert {"hybrid-vc", "hybrid-mw", "hybrid-mw-rpe", "hybrid-vc-small", "hybrid-mw-small"} <= set(
        preset_names("hybrid")
    )
    for name in preset_names("hybrid"):
        data = load_config(name, "hybrid")
        data.pop("sweep", None)
        resolve_config(data)


def test_medium_presets_are_full_resolution_with_early_stopping():
    for name in ("hybrid-vc-medium", "hybrid-mw-medium", "hybrid-mw-rpe-medium"):
        cfg = resolve_config(load_config(name, "hybrid"))
        assert cfg["model"]["downsample"] == 1 and cfg["training"]["patience"] is not None, name
        assert cfg["training"]["bn_recalibration"] == 64, name
    paper = resolve_config(load_config("hybrid-vc", "hybrid"))
    assert paper["training"]["patience"] is None and paper["training"]["epochs"] == 30
    assert paper["training"]["bn_recalibration"] == 0
    for bad in (0, 1.5, True, "3"):
        with pytest.raises(ValueError, match="training.patience: expected null"):
            resolve_config({"training": {"patience": bad}})


def test_early_stopping_keeps_and_loads_the_best_epoch(dataset, tmp_path):
    cfg = tiny_hybrid_config("compass", epochs=5, batches=2)
    cfg["training"]["patience"] = 1
    run = tmp_path / "es"
    out = train_hybrid(cfg, dataset, run, progress=False)
    best = torch.load(run / "best.pt", weights_only=False)
    assert out["best_epoch"] == best["epoch"] and out["best_val_pr_auc"] == pytest.approx(best["best"])
    assert out["epochs"] == 5 or (out["stopped_early"] and out["epochs"] == best["epoch"] + 1)
    kept = load_hybrid(run).state_dict()
    assert all(torch.equal(kept[k].cpu(), v) for k, v in best["model"].items())
    # without patience a run keeps no best.pt and loads its last epoch (as before)
    plain = tiny_hybrid_config("compass", epochs=1, batches=1)
    train_hybrid(plain, dataset, tmp_path / "plain", progress=False)
    assert not (tmp_path / "plain" / "best.pt").exists()


def test_pose_objective_runs(dataset, tmp_path):
    cfg = tiny_hybrid_config("minwarping", epochs=1, batches=2, fine_search=False)
    cfg.update(
        objective="pose",
        pose={"pairs": 3, "max_node_distance": 2.0, "temperature": 1.0, "min_bearing_distance": 0.05},
    )
    summary = train_hybrid(cfg, dataset, tmp_path / "rpe", progress=False)
    assert summary["objective"] == "pose" and "val_pr_auc" not in summary
    assert 0 <= summary["val_pose_error_deg"] <= 180 and 0 <= summary["baseline_val_pose_error_deg"] <= 180
    row = read_checkpoint(tmp_path / "rpe", "hybrid")["metrics"][-1]
    assert row["val_pose_error_deg"] == pytest.approx(
        0.5 * (row["val_rotation_error_deg"] + row["val_bearing_error_deg"])
    )
    with pytest.raises(ValueError, match="needs model.method 'minwarping'"):
        resolve_config({"objective": "pose", "model": {"method": "compass"}})


def test_pose_early_stopping_keeps_the_smallest_pose_error(dataset, tmp_path):
    """The pose objective stops early on the validation pose error: best.pt is the epoch with the
    smallest one (not the largest, as for PR AUC)."""
    cfg = tiny_hybrid_config("minwarping", epochs=4, batches=2, fine_search=False)
    cfg.update(
        objective="pose",
        pose={"pairs": 3, "max_node_distance": 2.0, "temperature": 1.0, "min_bearing_distance": 0.05},
    )
    cfg["training"]["patience"] = 2
    cfg["training"]["lr"] = 0.05  # large steps: the validation error moves between epochs
    out = train_hybrid(cfg, dataset, tmp_path / "rpe", progress=False)
    errors = [h["val_pose_error_deg"] for h in read_checkpoint(tmp_path / "rpe", "hybrid")["metrics"]]
    best = torch.load(tmp_path / "rpe" / "best.pt", weights_only=False)
    assert best["epoch"] == out["best_epoch"] == 1 + int(np.argmin(errors))
    assert out["best_val_pose_error_deg"] == pytest.approx(min(errors)) == pytest.approx(best["best"])


def test_pose_validation_scores_the_estimates(dataset):
    """PoseValidation's figures: 0 for the true poses, the offset for a biased estimator; bearings only
    for pairs at least pose.min_bearing_distance apart."""
    from types import SimpleNamespace

    from vpr.learning.hybrid.pose_training import PoseValidation

    val = load_split(dataset, "validation")
    cfg = resolve_config({"objective": "pose", "model": {"method": "minwarping"},
                          "pose": {"max_node_distance": 2.0}, "validation": {"positions": 30}})  # fmt: skip
    pv = PoseValidation(cfg, val)
    b = pv.batch
    rows = zip(b.snapshot.tolist(), b.current.tolist(), b.alpha, b.psi, strict=True)
    truth = {(s, c): (a, p) for s, c, a, p in rows}

    class Biased:
        def __init__(self, d_alpha: float, d_psi: float) -> None:
            self.d = (d_alpha, d_psi)

        def estimate(self, s, c):
            a, p = truth[(s, c)]
            return SimpleNamespace(alpha=a + self.d[0], psi=p + self.d[1])

    ident = {int(i): int(i) for i in pv.image_indices()}  # "images" are the indices themselves
    zero = {"rotation": 0, "bearing": 0, "pose": 0}
    assert pv.errors(Biased(0.0, 0.0), ident) == pytest.approx(zero, abs=1e-9)
    e = pv.errors(Biased(np.radians(20.0), np.radians(-10.0)), ident)
    assert e == pytest.approx({"rotation": 10.0, "bearing": 20.0, "pose": 15.0})
    assert np.array_equal(pv.with_bearing, b.distance >= 0.05)
    with pytest.raises(ValueError, match="pose.min_bearing_distance"):
        PoseValidation({**cfg, "pose": {**cfg["pose"], "min_bearing_distance": 1e6}}, val)


def test_cuda_device_without_gpu_is_a_clear_error(dataset, tmp_path):
    if torch.cuda.is_available():
        pytest.skip("a CUDA GPU is present: the error path does not apply")
    with pytest.raises(ValueError, match="no CUDA GPU is available"):
        train_hybrid(tiny_hybrid_config("compass"), dataset, tmp_path / "run", device="cuda", progress=False)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA GPU on this machine")
def test_cuda_training_runs(dataset, tmp_path):
    summary = train_hybrid(
        tiny_hybrid_config("minwarping", epochs=1, batches=2),
        dataset,
        tmp_path / "gpu",
        device="cuda",
        progress=False,
    )
    assert summary["device"].startswith("cuda") and summary["triplets_per_s"] > 0


def test_format_of_the_checkpoint_round_trips(dataset, tmp_path):
    train_hybrid(tiny_hybrid_config("compass", epochs=1, batches=1), dataset, tmp_path / "f", progress=False)
    model = load_hybrid(tmp_path / "f")
    np.testing.assert_allclose(model.in_fmt.elevations, get_format("pano288").elevations)


def test_margin_sweep_command(dataset, tmp_path, capsys):
    cfg = {"kind": "hybrid", **tiny_hybrid_config("compass", epochs=1, batches=1)}
    cfg["sweep"] = {"key": "loss.margin", "values": [0.2, 0.6]}
    cfg["validation"]["baseline"] = False
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump(cfg))
    argv = [
        "train",
        "hybrid",
        str(tmp_path / "sweep.yaml"),
        "--dataset",
        str(dataset),
        "--out",
        str(tmp_path / "s"),
    ]
    assert _main([*argv, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert doc["sweep"] == "loss.margin" and [r["value"] for r in doc["runs"]] == [0.2, 0.6]
    assert (
        yaml.safe_load((tmp_path / "s" / "margin-0.6" / "config.yaml").read_text())["loss"]["margin"] == 0.6
    )
    assert set(load_config("hybrid-vc-margin-sweep", "hybrid")["sweep"]["values"]) == {
        0.2,
        0.4,
        0.6,
        0.8,
        1.0,
    }


def test_bn_recalibration_changes_only_the_stored_statistics(dataset, tmp_path):
    cfg = tiny_hybrid_config("compass", epochs=2, batches=2)
    train_hybrid(cfg, dataset, tmp_path / "plain", progress=False)
    cfg["training"]["bn_recalibration"] = 12
    train_hybrid(cfg, dataset, tmp_path / "recal", progress=False)
    # training-mode batch norm ignores the running statistics: the same losses and weights
    assert _losses(tmp_path / "plain") == _losses(tmp_path / "recal")
    plain = read_checkpoint(tmp_path / "plain" / "checkpoints" / "epoch_002.pt", "hybrid")["model"]
    recal = read_checkpoint(tmp_path / "recal" / "checkpoints" / "epoch_002.pt", "hybrid")["model"]
    stats = [k for k in plain if k.endswith(("running_mean", "running_var"))]
    weights = [k for k in plain if k not in stats and "num_batches" not in k]
    assert stats and all(torch.equal(plain[k], recal[k]) for k in weights)
    assert all(not torch.allclose(plain[k], recal[k], atol=1e-3) for k in stats if k.endswith("running_var"))
    # recalibrating the plain run's checkpoint afterwards gives what the training stored
    out = recalibrate_checkpoint(tmp_path / "plain" / "checkpoints" / "epoch_002.pt", dataset,
                                 tmp_path / "after" / "e2.pt", images=12)  # fmt: skip
    e2 = str(tmp_path / "plain" / "checkpoints" / "epoch_002.pt")
    argv = ["train", "recalibrate", e2, "--dataset", str(dataset), "--out", str(tmp_path / "cli.pt")]
    assert _main([*argv, "--images", "12"]) == 0
    cli = read_checkpoint(tmp_path / "cli.pt", "hybrid")["model"]
    assert all(torch.equal(cli[k], read_checkpoint(out, "hybrid")["model"][k]) for k in stats)
    after = read_checkpoint(out, "hybrid")
    assert after["config"]["training"]["bn_recalibration"] == 12
    assert all(torch.allclose(after["model"][k], recal[k], rtol=1e-4, atol=1e-6) for k in stats)
    images = load_split(dataset, "training")
    idx = recalibration_images(images, 12, 3)
    assert idx.size == 12 and np.unique(idx).size == 12
    assert np.array_equal(idx, recalibration_images(images, 12, 3))
    assert recalibration_images(images, 10**6, 3).size == len(images)
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="training.bn_recalibration"):
            resolve_config({"training": {"bn_recalibration": bad}})


def test_runs_from_before_bn_recalibration_resume(dataset, tmp_path):
    cfg = tiny_hybrid_config("compass", epochs=1, batches=1)
    train_hybrid(cfg, dataset, tmp_path / "old", progress=False)
    ckpt = torch.load(tmp_path / "old" / "last.pt", weights_only=False)
    del ckpt["config"]["training"]["bn_recalibration"]  # as a checkpoint of an earlier version
    del ckpt["config"]["training"]["init"]
    del ckpt["config"]["pose"]["tilted_pairs"]
    torch.save(ckpt, tmp_path / "old" / "last.pt")
    cfg["training"]["epochs"] = 2
    assert train_hybrid(cfg, dataset, tmp_path / "old", resume=True, progress=False)["epochs"] == 2
    cfg["training"]["bn_recalibration"] = 4  # a real change of the config is still refused
    cfg["training"]["epochs"] = 3
    with pytest.raises(ValueError, match="training.bn_recalibration"):
        train_hybrid(cfg, dataset, tmp_path / "old", resume=True, progress=False)


def test_training_init_starts_the_cnn_from_another_run(dataset, tmp_path):
    """training.init copies a run's CNN (weights and batch-norm statistics) into a fresh run, across
    objective, search grid and downsample; a resumed run keeps its own weights; another CNN is refused."""
    vpr = tiny_hybrid_config("minwarping", epochs=1, batches=1, fine_search=False)
    train_hybrid(vpr, dataset, tmp_path / "vpr", progress=False)
    source = read_checkpoint(tmp_path / "vpr", "hybrid")["model"]
    cnn = {k[4:]: v for k, v in source.items() if k.startswith("cnn.")}
    cfg = tiny_hybrid_config("minwarping", epochs=1, batches=1, fine_search=False, downsample=2,
                             n_alpha=48, n_psi=48)
    cfg.update(objective="pose",
               pose={"pairs": 3, "max_node_distance": 2.0, "temperature": 1.0, "min_bearing_distance": 0.05})
    cfg["training"].update(init=str(tmp_path / "vpr"), lr=0.0)  # lr 0: the weights stay the source's
    train_hybrid(cfg, dataset, tmp_path / "rpe", progress=False)
    rpe = read_checkpoint(tmp_path / "rpe", "hybrid")
    assert rpe["config"]["training"]["init"] == str(tmp_path / "vpr")
    params = [k for k, _ in HybridModel(rpe["config"]["model"], get_format("pano288")).cnn.named_parameters()]
    assert params and all(torch.equal(rpe["model"]["cnn." + k], cnn[k]) for k in params)
    # resuming does not re-apply the init, even when the source is gone
    (tmp_path / "vpr" / "last.pt").rename(tmp_path / "moved.pt")
    cfg["training"]["epochs"] = 2
    assert train_hybrid(cfg, dataset, tmp_path / "rpe", resume=True, progress=False)["epochs"] == 2
    model = HybridModel(tiny_hybrid_config("compass")["model"], get_format("pano288"))
    with pytest.raises(ValueError, match=r"its CNN differs from this config's at model.cnn_preset \('mw' th"):
        init_cnn(model, tmp_path / "moved.pt")
    with pytest.raises(FileNotFoundError, match="no checkpoint at"):
        init_cnn(model, tmp_path / "vpr")
    with pytest.raises(ValueError, match="training.init: expected null or the path"):
        resolve_config({"training": {"init": 3}})


def test_pose_runs_from_before_tilted_pairs_resume_as_they_were(dataset, tmp_path):
    cfg = tiny_hybrid_config("minwarping", epochs=1, batches=1, fine_search=False)
    cfg.update(objective="pose", pose={"pairs": 3, "max_node_distance": 2.0, "temperature": 1.0,
                                       "min_bearing_distance": 0.05, "tilted_pairs": True})
    train_hybrid(cfg, dataset, tmp_path / "old", progress=False)
    ckpt = torch.load(tmp_path / "old" / "last.pt", weights_only=False)
    del ckpt["config"]["pose"]["tilted_pairs"]  # as a checkpoint of an earlier version (which drew them)
    torch.save(ckpt, tmp_path / "old" / "last.pt")
    cfg["training"]["epochs"] = 2
    assert train_hybrid(cfg, dataset, tmp_path / "old", resume=True, progress=False)["epochs"] == 2
    del cfg["pose"]["tilted_pairs"]  # today's default (upright pairs) is another config: refused
    cfg["training"]["epochs"] = 3
    with pytest.raises(ValueError, match="pose.tilted_pairs"):
        train_hybrid(cfg, dataset, tmp_path / "old", resume=True, progress=False)


def test_init_option_of_the_cli(dataset, tmp_path, capsys):
    cfg_file = tmp_path / "tiny.yaml"
    tiny = tiny_hybrid_config("compass", epochs=1, batches=1)
    cfg_file.write_text(yaml.safe_dump({"kind": "hybrid", **tiny}))
    args = ["train", "hybrid", str(cfg_file), "--dataset", str(dataset), "--json"]
    assert _main([*args, "--out", str(tmp_path / "a")]) == 0
    with pytest.raises(FileNotFoundError, match="--init: no checkpoint at"):  # the CLI: one line, exit 2
        _main([*args, "--out", str(tmp_path / "b"), "--init", str(tmp_path / "nothing")])
    assert _main([*args, "--out", str(tmp_path / "b"), "--init", str(tmp_path / "a")]) == 0
    cfg = read_checkpoint(tmp_path / "b", "hybrid")["config"]
    assert cfg["training"]["init"] == str((tmp_path / "a").resolve())
