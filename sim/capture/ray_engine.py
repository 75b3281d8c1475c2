"""Ray as the distributed engine of dataset generation (optional dependency ``ray``).

Jobs go out as Ray tasks of one chunk each; a task renders its jobs in a Ray worker (which keeps
one :class:`~sim.capture.worker.JobRenderer` per spec, so scenes are built once per setting and
worker) and returns PNG bytes. This process writes them with the same atomic writer as the local
engine, so a remote cluster needs no shared file system and the files do not depend on the
number or placement of workers.

``--ray ADDRESS`` connects to a user's cluster (``ray.init(address=ADDRESS)``; that is the user's
network). ``--ray local`` starts a local Ray that contacts nothing but loopback, as DESIGN.md
("Third-party facts", Ray 2.60) prescribes: :func:`start_local_ray`.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sim.capture import writer
from sim.capture.plan import CaptureJob
from sim.capture.spec import DatasetSpec

__all__ = ["start_local_ray", "loopback_env", "run_ray", "require_ray"]

_RENDERERS: dict[str, Any] = {}  # per Ray worker process: spec fingerprint -> JobRenderer


def require_ray() -> Any:
    """Import ``ray`` or raise ``ValueError`` with the install command."""
    try:
        import ray
    except ImportError:
        raise ValueError("the Ray engine needs the optional dependency ray: "
                         "pip install 'ray==2.60.*'") from None
    return ray


def loopback_env(home: Path) -> dict[str, str]:
    """Environment for a loopback-only local Ray: usage stats off, node IP 127.0.0.1, and a
    ``HOME`` holding ``ray_bootstrap_config.yaml`` with ``provider: {type: local}`` (which stops
    the cloud-metadata probe). Creates ``home`` and the file."""
    home.mkdir(parents=True, exist_ok=True)
    (home / "ray_bootstrap_config.yaml").write_text("provider: {type: local}\n", encoding="utf-8")
    return {"RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
            "HOME": str(home)}


def start_local_ray(run_dir: Path, num_cpus: int) -> str:
    """Start a loopback-only local Ray in this process; return its GCS address.

    Follows DESIGN.md "Third-party facts": :func:`loopback_env` (set in ``os.environ`` so the Ray
    processes inherit it), ``include_dashboard=False`` and ``_temp_dir`` inside ``run_dir``
    (``run_dir/ray``; keep ``run_dir`` short: Ray's socket paths must stay under 107 bytes).
    """
    if "ray" in sys.modules and sys.modules["ray"]._private.ray_constants.ENABLE_RAY_CLUSTER:
        raise ValueError("start_local_ray must run before ray is imported in this process: Ray "
                         "reads RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER at import time")
    run_dir = Path(run_dir).resolve()
    os.environ.update(loopback_env(run_dir / "ray-home"))  # before ``import ray``: read at import
    ray = require_ray()
    temp = run_dir / "ray"
    temp.mkdir(parents=True, exist_ok=True)
    ctx = ray.init(num_cpus=int(num_cpus), include_dashboard=False, _temp_dir=str(temp),
                   object_store_memory=200 * 1024 * 1024, log_to_driver=False,
                   configure_logging=False)
    return str(ctx.address_info.get("gcs_address") or ctx.address_info.get("address"))


def connect_ray(address: str, run_dir: Callable[[], Path], workers: int) -> tuple[Any, bool, Path | None]:
    """``(ray, started, local_dir)``: Ray connected to ``address``. ``"local"`` starts a
    loopback-only local Ray with its session files in ``run_dir()`` (:func:`start_local_ray`;
    ``local_dir`` is that folder) unless one is running in this process. ``started``: this call
    started or initialised Ray (shut it down afterwards)."""
    started, local_dir = False, None
    if address == "local" and not ("ray" in sys.modules and sys.modules["ray"].is_initialized()):
        local_dir = run_dir()
        start_local_ray(local_dir, workers)
        started = True
    ray = require_ray()
    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=False, configure_logging=False)
        started = True
    return ray, started, local_dir


def _local_run_dir(out: Path) -> Path:
    """Folder for a ``--ray local`` instance: ``out/.ray``, or a fresh ``/tmp/panonav-ray-*``
    folder when ``out`` is so deep that Ray's socket paths would pass 107 bytes."""
    run = Path(out).resolve() / ".ray"
    if len(str(run)) <= 40:
        return run
    return Path(tempfile.mkdtemp(prefix="panonav-ray-"))


def _render_chunk(spec: DatasetSpec, origins: dict[str, tuple[float, float]],
                  jobs: list[CaptureJob]) -> list[tuple[CaptureJob, dict[str, bytes]]]:
    """Ray task body: render ``jobs`` to PNG bytes (runs in a Ray worker process)."""
    from sim.capture.engine import single_thread_worker
    from sim.capture.worker import JobRenderer

    single_thread_worker()
    key = json.dumps(spec.to_dict(), sort_keys=True)
    r = _RENDERERS.get(key)
    if r is None:
        for old in _RENDERERS.values():
            old.close()
        _RENDERERS.clear()
        r = _RENDERERS[key] = JobRenderer(spec, origins)
    return [(job, r.render_png(job)) for job in jobs]


#: seconds to wait for a TCP connection to a Ray cluster before giving up
CONNECT_TIMEOUT_S = 5.0


def check_ray_address(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Fail fast on a Ray address that cannot be reached (``ray.init`` itself waits for minutes).

    ``"local"`` and ``"auto"`` pass; ``[ray://]HOST:PORT`` must parse and accept a TCP connection
    within ``timeout`` seconds.

    Raises:
        ValueError: ``--ray ADDRESS``: malformed, unknown host, refused or timed out.
    """
    if address in ("local", "auto"):
        return
    hostport = address.removeprefix("ray://")
    host, sep, port_text = hostport.rpartition(":")
    if not sep or not host or not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise ValueError(f"--ray {address!r}: expected 'local', 'auto' or [ray://]HOST:PORT "
                         "with a port in 1..65535")
    try:
        with socket.create_connection((host.strip("[]"), int(port_text)), timeout=timeout):
            pass
    except TimeoutError:
        raise ValueError(f"--ray {address!r}: no answer within {timeout:g} s; expected a running "
                         "Ray cluster there (or use --ray local)") from None
    except OSError as err:
        raise ValueError(f"--ray {address!r}: cannot connect ({err.strerror or err}); expected a "
                         "running Ray cluster there (or use --ray local)") from None


def run_ray(spec: DatasetSpec, out: Path, origins: dict[str, tuple[float, float]],
            chunks: list[list[CaptureJob]], workers: int, address: str, bar: Any) -> None:
    """Render ``chunks`` as Ray tasks (at most ``2 * workers`` in flight) and write the results.

    Args:
        address: Ray address for ``ray.init(address=...)``, or ``"local"`` (start a loopback-only
            Ray with ``workers`` CPUs inside ``out``). If Ray is already initialised in this
            process, that instance is used.
    """
    ray, started, local_dir = connect_ray(address, lambda: _local_run_dir(out), workers)
    scratch = local_dir if local_dir is not None and local_dir.parent != Path(out).resolve() else None
    try:
        task = ray.remote(num_cpus=1, max_retries=2)(_render_chunk)
        spec_ref, origins_ref = ray.put(spec), ray.put(origins)
        todo = list(reversed(chunks))
        running: list[Any] = []
        while todo or running:
            while todo and len(running) < 2 * workers:
                running.append(task.remote(spec_ref, origins_ref, todo.pop()))
            done, running = ray.wait(running, num_returns=1)
            for job, pngs in ray.get(done[0]):
                bar.update(len(writer.commit_job(out, job, pngs)))
    finally:
        if started:
            ray.shutdown()
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
