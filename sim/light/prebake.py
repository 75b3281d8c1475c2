"""Baking many (setting, variant) pairs ahead of use, in parallel worker processes.

Each job builds its setting with ``lighting="baked"`` in that variant, which bakes it (or finds it
in the cache, :mod:`sim.light.cache`); the cache is what the caller's later builds read. Workers
are spawned processes, one core each (``LP_NUM_THREADS``/``OMP_NUM_THREADS`` = 1).
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context


@dataclass(frozen=True)
class BakeRow:
    """Summary of one job: seconds (wall, CPU; 0 on a cache hit), texels, rays, cache hit."""

    scene: str
    variant: str
    seconds: float
    cpu_seconds: float
    texels: int
    rays: int
    cached: bool


def bake_job(scene: str, variant: str, use_cache: bool = True, seed: int | None = None) -> BakeRow:
    """Bake one variant of one setting (in this process; ``seed`` as for ``build_scene``)."""
    from sim.world.builder import build_scene

    if not use_cache:
        os.environ["PANONAV_BAKE_NO_CACHE"] = "1"
    s = build_scene(scene, seed, lighting="baked", variant=variant)
    r = s.bake.atlases[variant]
    return BakeRow(s.name, variant, r.seconds, r.cpu_seconds, r.texels, r.rays, r.cached)


def _init_worker() -> None:
    for key in ("LP_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[key] = "1"


def jobs_for(scenes: list[str], variants: list[str] | None) -> list[tuple[str, str]]:
    """(setting, variant) pairs: every variant of each setting, or the named ones (ValueError
    naming the setting when it lacks one)."""
    from sim.world.spec import load_spec

    out = []
    for name in scenes:
        spec = load_spec(name)
        names = list(spec.variants) if not variants else variants
        missing = [v for v in names if v not in spec.variants]
        if missing:
            valid = ", ".join(spec.variants)
            raise ValueError(f"setting {spec.name!r} has no variant {missing}; valid: {valid}")
        out.extend((spec.name, v) for v in names)
    return out


def prebake(jobs: list[tuple[str, str]], workers: int = 1, use_cache: bool = True,
            progress: bool = True, seed: int | None = None) -> list[BakeRow]:
    """Run ``jobs`` ((setting, variant) pairs) on ``workers`` processes (1 = in this process);
    rows in job order. A progress bar goes to stderr when ``progress``; ``seed`` overrides the
    scenes' seeds as in ``build_scene``."""
    from tqdm import tqdm

    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    rows: dict[int, BakeRow] = {}
    bar = tqdm(total=len(jobs), desc="bake", unit="variant", disable=not progress)
    if workers == 1:
        for i, (s, v) in enumerate(jobs):
            rows[i] = bake_job(s, v, use_cache, seed)
            bar.set_postfix_str(f"{s}/{v}")
            bar.update()
    else:
        ctx = get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker) as pool:
            futs = {pool.submit(bake_job, s, v, use_cache, seed): i for i, (s, v) in enumerate(jobs)}
            for f in as_completed(futs):
                i = futs[f]
                rows[i] = f.result()
                bar.set_postfix_str(f"{jobs[i][0]}/{jobs[i][1]}")
                bar.update()
    bar.close()
    return [rows[i] for i in range(len(jobs))]
