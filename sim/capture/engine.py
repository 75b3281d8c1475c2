"""Dataset generation: plan -> metadata -> render pending jobs (process pool or Ray) -> index.

:func:`generate` is the library entry point behind ``panonav dataset generate``. With
``workers == 1`` jobs run in this process; with more, in a ``spawn`` process pool; either way
each worker renders on one core (:func:`single_thread_worker`) and holds one
:class:`~sim.capture.worker.JobRenderer` (a scene and renderer per setting, built once), and
local workers write their own files. With ``ray_address`` the jobs run as Ray tasks that return
PNG bytes, and this process writes them (so a remote cluster needs no shared file system); see
:mod:`sim.capture.ray_engine`. In every case the files depend only on the spec and seed.
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import os
import resource
import shutil
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from sim.capture import writer
from sim.capture.plan import CaptureJob, plan_jobs, shift_steps
from sim.capture.spec import DatasetSpec
from sim.capture.worker import JobRenderer, resolve_origins
from vpr.data.store import panonav_version

__all__ = ["GenerateResult", "generate", "build_metadata", "chunk_jobs", "panonav_version"]


@dataclass(frozen=True)
class GenerateResult:
    """Outcome of :func:`generate`. Times in seconds; ``images_per_s`` = rendered images per
    second of the render phase (pool or Ray start-up included, planning and index excluded);
    ``cpu_ms_per_image`` = CPU time of this process and its local workers during the render phase
    per rendered image (independent of other load on the machine; ``None`` with Ray)."""

    out: str
    images: int
    rendered: int
    skipped: int
    render_seconds: float
    total_seconds: float
    images_per_s: float
    workers: int
    engine: str
    cpu_ms_per_image: float | None = None

    def summary(self) -> str:
        """One human-readable line."""
        cpu = f", {self.cpu_ms_per_image:.1f} ms CPU/image" if self.cpu_ms_per_image else ""
        return (f"{self.images} images in {self.out}: {self.rendered} rendered, {self.skipped} already "
                f"there; {self.images_per_s:.1f} images/s with {self.workers} worker(s) "
                f"({self.engine}{cpu}); render {self.render_seconds:.1f} s, total "
                f"{self.total_seconds:.1f} s")


def _camera_info(name: str) -> dict[str, Any]:
    from sim.camera.config import load_camera

    cam = load_camera(name)
    return {"config": name, "model": cam.name, "class": type(cam).__name__,
            "parameters": json.loads(json.dumps(asdict(cam)))}


def _format_info(spec: DatasetSpec, camera: dict[str, Any]) -> dict[str, Any]:
    from vpr.data.formats import format_info, get_format

    photo = spec.photometric_params()
    bits = 16 if spec.hdr or (photo is not None and photo.bits == 12) else 8
    out: dict[str, Any] = {}
    for f in spec.formats:
        if f == "fisheye":
            w, h = camera["parameters"]["size"]
            out[f] = {"width": w, "height": h, "channels": 3, "bit_depth": bits,
                      "kind": "fisheye", "camera": camera["model"]}
        else:
            out[f] = format_info(get_format(f), bits)
    return out


def build_metadata(spec: DatasetSpec, origins: dict[str, tuple[float, float]],
                   lighting: str | None = None) -> dict[str, Any]:
    """The ``metadata.json`` content (format described in :mod:`sim.capture.writer`).

    ``lighting``: the lighting mode recorded for every setting (``"real"`` for a camera capture);
    None = the mode each setting renders with (:func:`resolved_lighting`)."""
    camera = _camera_info(spec.camera)
    sd = spec.to_dict()
    settings = {s["name"]: {"scene": s["scene"], "split": s["split"], "grid": s["grid"],
                            "origin": list(origins[s["name"]]), "variants": s["variants"],
                            "lighting": lighting or resolved_lighting(spec, s["scene"])}
                for s in sd["settings"]}
    meta = {"format": writer.FORMAT_NAME, "format_version": writer.FORMAT_VERSION,
            "panonav_version": panonav_version(), "name": spec.name, "seed": spec.seed,
            "spec": sd, "camera": camera, "formats": _format_info(spec, camera),
            "settings": settings, "shift_steps": shift_steps(spec),
            "headings_deg": list(spec.headings_deg), "hdr": spec.hdr,
            "units": {"x": "m", "y": "m", "yaw": "rad", "tilt_x": "rad", "tilt_y": "rad",
                      "heading": "deg", "origin": "m", "spacing": "m"}}
    return json.loads(json.dumps(meta))  # plain JSON types (tuples -> lists)


def _cpu_seconds() -> float:
    """User + system CPU seconds of this process and its finished children."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def chunk_jobs(jobs: list[CaptureJob], size: int) -> list[list[CaptureJob]]:
    """Split ``jobs`` into runs of at most ``size`` that share one (setting, variant)."""
    chunks: list[list[CaptureJob]] = []
    for job in jobs:
        last = chunks[-1] if chunks else None
        if last and len(last) < size and (last[0].setting, last[0].variant) == (job.setting, job.variant):
            last.append(job)
        else:
            chunks.append([job])
    return chunks


def _prepare(spec: DatasetSpec, out: Path) -> dict[str, tuple[float, float]]:
    """Create/check ``out`` and its metadata; return the grid origins."""
    out.mkdir(parents=True, exist_ok=True)
    writer.remove_stale_temp(out)
    meta = writer.read_metadata(out)
    if meta is not None:
        wanted = json.loads(json.dumps(spec.to_dict()))
        if meta.get("spec") != wanted:
            raise ValueError(f"{out}: holds a dataset of another spec ({meta.get('name')!r}, seed "
                             f"{meta.get('seed')}); choose an empty --out folder")
        return {k: (v["origin"][0], v["origin"][1]) for k, v in meta["settings"].items()}
    leftovers = [n for n in ("images", "records", "index.parquet", "index.csv") if (out / n).exists()]
    if leftovers:
        raise ValueError(f"{out}: holds dataset files ({', '.join(leftovers)}) but no metadata.json, "
                         "so they cannot be checked against the spec; choose an empty --out folder")
    origins = resolve_origins(spec)
    writer.write_metadata(out, build_metadata(spec, origins))
    return origins


# ----------------------------------------------------------------------------- process pool
_STATE: dict[str, Any] = {}


def single_thread_worker(opencv: bool = True) -> None:
    """Make this worker use one core, so ``workers`` = cores: Mesa llvmpipe render threads
    (``LP_NUM_THREADS=1``; read when the process makes its first GL context; a value the user set
    is kept) and, with ``opencv``, OpenCV's threads. Images do not depend on either."""
    os.environ.setdefault("LP_NUM_THREADS", "1")
    if opencv:
        import cv2

        cv2.setNumThreads(1)


def die_with_parent(parent_pid: int) -> None:
    """Make this worker process end, quietly, when its parent ``parent_pid`` dies (even by SIGKILL):
    Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)``; elsewhere a no-op. Exits at once if the parent is
    already gone. Atomic writes make a killed worker harmless (its temp file is removed on resume)."""
    import ctypes
    import signal
    import sys

    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - no prctl in this libc
        return
    if os.getppid() != parent_pid:
        os._exit(0)


def _init_worker(spec: DatasetSpec, origins: dict[str, tuple[float, float]], out: str,
                 in_process: bool = False, parent_pid: int | None = None) -> None:
    if parent_pid is not None:
        die_with_parent(parent_pid)
    single_thread_worker(opencv=not in_process)  # leave the caller's OpenCV settings alone
    _STATE["renderer"] = JobRenderer(spec, origins)
    _STATE["out"] = Path(out)


def _run_chunk(jobs: list[CaptureJob]) -> int:
    """Render and commit ``jobs``; writing (fsync) overlaps with rendering the next job. Returns
    the number of images written once all of them are committed."""
    r: JobRenderer = _STATE["renderer"]
    with ThreadPoolExecutor(max_workers=2) as io:
        pending = [io.submit(writer.commit_job, _STATE["out"], job, r.render_png(job)) for job in jobs]
        return sum(len(f.result()) for f in pending)


def _run_local(spec: DatasetSpec, out: Path, origins: dict[str, tuple[float, float]],
               chunks: list[list[CaptureJob]], workers: int, bar: Any) -> None:
    if workers == 1:
        _init_worker(spec, origins, str(out), in_process=True)
        try:
            for c in chunks:
                bar.update(_run_chunk(c))
        finally:
            _STATE.pop("renderer").close()
        return
    ctx = mp.get_context("spawn")
    with ctx.Pool(workers, initializer=_init_worker,
                  initargs=(spec, origins, str(out), False, os.getpid())) as pool:
        for n in pool.imap_unordered(_run_chunk, chunks):
            bar.update(n)


def resolved_lighting(spec: DatasetSpec, scene: str) -> str:
    """The lighting mode (``classic`` / ``baked``) a setting of ``scene`` renders with: the dataset
    spec's ``lighting``, else the scene spec's default."""
    from sim.world.builder import resolve_lighting
    from sim.world.spec import load_spec

    return resolve_lighting(load_spec(scene).data, spec.lighting)


def _prebake(spec: DatasetSpec, jobs: list, workers: int, progress: bool) -> None:
    """Bake once, in parallel, the (scene, variant) atlases the pending ``jobs`` of settings with
    baked lighting (the dataset spec's ``lighting``, else the scene spec's) need, so render
    workers find them cached."""
    from sim.light.prebake import prebake

    by_name = {s.name: s for s in spec.settings}
    baked = {n for n, s in by_name.items() if resolved_lighting(spec, s.scene) == "baked"}
    pairs = sorted({(by_name[j.setting].scene, j.scene_variant) for j in jobs if j.setting in baked})
    if pairs:
        prebake(pairs, workers=min(workers, len(pairs)), progress=progress, seed=spec.scene_seed)


def generate(spec: DatasetSpec, out: str | Path, workers: int = 1, ray_address: str | None = None,
             progress: bool = True, chunk_size: int | None = None) -> GenerateResult:
    """Generate (or finish) the dataset of ``spec`` in folder ``out``.

    Args:
        spec: validated dataset spec.
        out: output folder; an existing dataset of the same spec is resumed.
        workers: local worker processes (``workers == 1``: in this process), or Ray tasks in
            flight with ``ray_address``.
        ray_address: a Ray cluster address (``ray.init(address=...)``), or ``"local"`` to start a
            loopback-only local Ray inside ``out`` (DESIGN.md "Third-party facts").
        progress: show a progress bar on stderr.
        chunk_size: jobs per task (default: about 8 tasks per worker, 4 to 64 jobs each).

    Raises:
        ValueError: bad arguments, a grid node that is not free, ``out`` holding another spec.
    """

    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if ray_address is not None:
        from sim.capture.ray_engine import check_ray_address

        check_ray_address(ray_address)
    t0 = time.perf_counter()
    out = Path(out)
    created = not out.exists()
    try:
        return _generate(spec, out, workers, ray_address, progress, chunk_size, t0)
    except BaseException:
        if created:
            _remove_if_no_images(out)
        raise


def _remove_if_no_images(out: Path) -> None:
    """Remove the folder ``out`` that a failed run created, unless it holds rendered images (kept
    for a resume): a failed ``generate`` leaves no empty ``--out`` folder behind."""
    if not out.is_dir() or any(p.is_file() and p.name != "metadata.json" for p in out.rglob("*")):
        return
    shutil.rmtree(out, ignore_errors=True)


def _generate(spec: DatasetSpec, out: Path, workers: int, ray_address: str | None, progress: bool,
              chunk_size: int | None, t0: float) -> GenerateResult:
    from tqdm import tqdm

    origins = _prepare(spec, out)
    jobs = plan_jobs(spec)
    pending = [j for j in jobs if writer.job_done(out, j, spec.formats) is None]
    nf = len(spec.formats)
    size = chunk_size or max(4, min(64, math.ceil(len(pending) / (8 * workers)) or 1))
    chunks = chunk_jobs(pending, size)
    engine = "in-process" if workers == 1 else "process pool"
    # with Ray the bakes run here, one after another (no local process pool beside Ray's workers)
    _prebake(spec, pending, 1 if ray_address else workers, progress)
    t1, c1 = time.perf_counter(), _cpu_seconds()
    with tqdm(total=len(pending) * nf, unit="img", desc=f"dataset {spec.name}", disable=not progress,
              dynamic_ncols=True) as bar:
        if pending and ray_address is not None:
            from sim.capture.ray_engine import run_ray

            engine = "ray"
            run_ray(spec, out, origins, chunks, workers, ray_address, bar)
        elif pending:
            _run_local(spec, out, origins, chunks, workers, bar)
    t2, c2 = time.perf_counter(), _cpu_seconds()
    writer.write_index(out, writer.read_records(out, jobs))
    rendered = len(pending) * nf
    return GenerateResult(str(out), len(jobs) * nf, rendered, (len(jobs) - len(pending)) * nf,
                          t2 - t1, time.perf_counter() - t0,
                          rendered / (t2 - t1) if rendered and t2 > t1 else 0.0, workers, engine,
                          (c2 - c1) * 1e3 / rendered if rendered and engine != "ray" else None)
