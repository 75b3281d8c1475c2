"""Fixtures of the agent tests: tiny checkpoints of every learned model, made the way ``panonav
train`` makes them (one session-scoped training per kind on the synthetic dataset of
``tests/helpers/hybrid_data.py``; a few seconds in all)."""

from __future__ import annotations

from pathlib import Path

import pytest
from hybrid_data import tiny_hybrid_config, write_training_dataset


@pytest.fixture(scope="session")
def learned_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """``{"hybrid-mw": RUN, "hybrid-vc": RUN, "cosplace": RUN, "data": DATASET}``: run folders
    written by the hybrid and retrieval trainers (1 epoch of 1-2 batches each)."""
    from vpr.learning.hybrid.train import train_hybrid
    from vpr.learning.retrieval.train import train_retrieval

    root = tmp_path_factory.mktemp("learned")
    data = write_training_dataset(root / "data")
    runs = {"data": data}
    for kind, method in (("hybrid-mw", "minwarping"), ("hybrid-vc", "compass")):
        train_hybrid(tiny_hybrid_config(method, epochs=1, batches=2), data, root / kind, progress=False)
        runs[kind] = root / kind
    cfg = {"name": "tiny-ret",
           "training": {"epochs": 1, "batches": 1, "batch_size": 4, "lr": 1e-3, "seed": 0, "threads": 1}}
    train_retrieval(cfg, data, root / "cosplace", progress=False)
    runs["cosplace"] = root / "cosplace"
    return runs
