"""``panonav bench minwarping``: per-phase timings of the MinWarping backends on one core.

Every figure is also printed as a ratio to an in-run reference, the *yardstick*
(:func:`yardstick_ms`: a fixed numpy workload timed in the same process), because the machines are
shared and noisy; single-thread times are CPU time of the calling thread (``time.thread_time``, the
fastest of a few calls), so other processes on the machine inflate them far less than wall-clock time.
The reference implementation's figures (WarpingSIMD, AVX2 build) are stated in yardsticks
(:data:`WARPINGSIMD_YARDSTICKS`), so the ratio to it can be printed in every run.

All three backends come from the one registry (:func:`vpr.holistic.backends.make_backend`) and are
timed through the backend protocol (``stack``, ``Stack.search``, ``search_batch``); only the torch
backward pass calls :mod:`vpr.holistic.backends.torch_search` directly (the protocol has no
gradients). Measures, on seeded realistic 288x48 pairs (analytic landmark scenes from
:mod:`vpr.holistic.synthetic` seen from random nearby poses, and low-pass filtered noise panoramas
with a rotated, slightly perturbed partner), after the edge filter (not timed), milliseconds per pair for:

- native: scale-plane stack, full search, their total, and the total with compass acceleration 0.3
  (the kernel's single-pair path is single-threaded);
- torch (``torch.set_num_threads(1)``): stack and search alone, stack + search forward, and
  forward + backward of the score with respect to both images, after one untimed warm-up
  (:func:`_torch_warm_up`); on the CPU float32 runs through the native float kernels unless
  ``PANONAV_TORCH_NATIVE=0`` (the report names the path);
- the numpy reference (:mod:`vpr.holistic.reference`): stack, search, total;

plus the ``offermann`` preset (stack + symmetric and fine search of
:class:`vpr.holistic.minwarping.MinWarping`), native batch throughput (1 query against ``maps`` map
images on ``threads`` threads: pairs per wall-clock second and per CPU second of all threads),
torch on one thread in CPU time (hard and soft-min search, forward + backward; :func:`_torch_per_thread`) and
the ratio of each figure to the numpy reference and to the yardstick in the same run. Medians over the
pairs. Figures depend on the machine; tests never assert on them (DESIGN.md "Performance").
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from vpr.data.formats import get_format
from vpr.holistic.backends import make_backend
from vpr.holistic.backends.base import BackendSetup
from vpr.holistic.preprocessing import edge_filter
from vpr.holistic.scale_planes import minwarping_scales
from vpr.holistic.synthetic import random_scene, render, smooth_noise_panorama
from vpr.holistic.template import build_template

__all__ = ["bench_pairs", "run_benchmark", "format_report", "format_torch_report", "yardstick_ms",
           "WARPINGSIMD_YARDSTICKS"]

N_ALPHA = N_PSI = 96
KEEP_PSI = round(0.3 * N_PSI)

#: The yardstick's size: blocks x columns of current-view columns (see :func:`yardstick_ms`).
YARDSTICK_BLOCKS, YARDSTICK_COLUMNS = 5, 17

#: WarpingSIMD (AVX2 build, one core, 288x48, 96x96, 9 planes) in yardsticks: its single search
#: (stack + search) is 6.1 yardsticks (issue 16, side by side on this machine kind); the compass
#: search and its defaults (double + fine search) scale with DESIGN.md's 2.7 and 8.3 ms against its
#: 4.6 ms. The yardstick's size was chosen so that it takes 4.6 / 6.1 = 0.75 ms of CPU time on the
#: 2-core AVX-512 machine of DESIGN.md "Performance" (measured there, under load: 0.72-0.76 ms).
WARPINGSIMD_YARDSTICKS = {
    "single": 6.1,
    "compass": 6.1 * 2.7 / 4.6,
    "double_fine": 6.1 * 8.3 / 4.6,
}


def bench_pairs(n: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` seeded raw uint8 ``[48, 288]`` (snapshot, current) pairs: landmark scenes and smooth noise."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        if k % 2 == 0:
            scene = random_scene(seed=int(rng.integers(1 << 30)))
            r, th = rng.uniform(0.1, 0.5), rng.uniform(-np.pi, np.pi)
            yaw_s, yaw_c = rng.uniform(-np.pi, np.pi, 2)
            out.append((render(scene, 0.0, 0.0, yaw_s), render(scene, r * np.cos(th), r * np.sin(th), yaw_c)))
        else:
            img = smooth_noise_panorama(rng)
            rolled = np.roll(img, int(rng.integers(288)), axis=1)
            noisy = np.clip(rolled + rng.normal(0, 6, img.shape), 0, 255)
            out.append((img, noisy.astype(np.uint8)))
    return out


def _time(fn: Callable[[], object], repeat: int = 1) -> float:
    """Milliseconds of CPU time of the calling thread of the fastest of ``repeat`` calls."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.thread_time()
        fn()
        best = min(best, time.thread_time() - t0)
    return best * 1e3


def yardstick_ms(repeat: int = 41, seed: int = 0) -> float:
    """The in-run reference: median CPU milliseconds (calling thread) of a fixed numpy workload, the
    float32 L1 numerators ``sum_r |S[r, i] - C[r, j]|`` of the 288 columns of a seeded 47 x 288
    snapshot against :data:`YARDSTICK_BLOCKS` blocks of :data:`YARDSTICK_COLUMNS` current-view
    columns, into preallocated buffers (so that the allocator's behaviour, which importing torch
    changes, does not enter). About 0.75 ms on the machine of DESIGN.md "Performance"."""
    rng = np.random.default_rng(seed)
    s = rng.standard_normal((47, 288)).astype(np.float32)
    cols = YARDSTICK_COLUMNS
    blocks = [rng.standard_normal((47, cols)).astype(np.float32) for _ in range(YARDSTICK_BLOCKS)]
    diff = np.empty((47, 288, YARDSTICK_COLUMNS), np.float32)
    num = np.empty((288, YARDSTICK_COLUMNS), np.float32)
    times = []
    for _ in range(repeat):
        t0 = time.thread_time()
        for c in blocks:
            np.subtract(s[:, :, None], c[:, None, :], out=diff)
            np.abs(diff, out=diff)
            np.sum(diff, axis=0, out=num)
        times.append(time.thread_time() - t0)
    return float(np.median(times) * 1e3)


def _native(pairs, setup: BackendSetup, out: dict) -> None:
    from vpr.holistic.backends.native import cpu_features

    kern = make_backend("native", setup)
    stack, search, comp = [], [], []
    for s, c in pairs:
        st = kern.stack(s, c)  # warm-up
        stack.append(_time(lambda s=s, c=c: kern.stack(s, c), 9))
        search.append(_time(lambda st=st: st.search(None, False), 9))
        comp.append(_time(lambda s=s, c=c: kern.stack(s, c).search(KEEP_PSI, False), 9))
    out["native_isa"] = f"{kern.isa} (cpu: {cpu_features()})"
    out["native_stack_ms"] = float(np.median(stack))
    out["native_search_ms"] = float(np.median(search))
    out["native_total_ms"] = out["native_stack_ms"] + out["native_search_ms"]
    out["native_compass_total_ms"] = float(np.median(comp))


def _offermann(raw_pairs, out: dict) -> None:
    """The ``offermann`` preset per pair: stack + symmetric coarse search + fine search (preprocessing
    not timed, as the native figures)."""
    from vpr.holistic.minwarping import MinWarping

    mw = MinWarping.preset("offermann")
    times = []
    for s, c in raw_pairs:
        a, b = mw.geometry.pair(s, c)
        mw.estimate_preprocessed(a, b)  # warm-up
        times.append(_time(lambda a=a, b=b: mw.estimate_preprocessed(a, b), 7))
    out["offermann_ms"] = float(np.median(times))


def _wall_and_cpu(fn: Callable[[], object], repeat: int = 2) -> tuple[float, float]:
    """(wall-clock s, CPU s of the whole process) of the fastest of ``repeat`` calls (by wall clock)."""
    best = (np.inf, np.inf)
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        run = (time.perf_counter() - w0, time.process_time() - c0)
        best = min(best, run)
    return best


def _batch(pairs, setup: BackendSetup, maps: int, threads: int, out: dict) -> None:
    kern = make_backend("native", setup)
    query = pairs[0][1]
    pool = np.stack([p[0] for p in pairs])
    batch = pool[np.arange(maps) % len(pool)]
    kern.search_batch(query, batch[: min(maps, 4)], False, None, threads)  # warm-up
    wall, cpu = _wall_and_cpu(lambda: kern.search_batch(query, batch, False, None, threads))
    out["batch_maps"], out["batch_threads"] = maps, threads
    out["batch_pairs_per_s"] = maps / wall
    out["batch_pairs_per_cpu_s"] = maps / cpu
    wall, cpu = _wall_and_cpu(lambda: kern.search_batch(query, batch, False, KEEP_PSI, threads))
    out["batch_compass_pairs_per_s"] = maps / wall


def _torch(pairs, setup: BackendSetup, out: dict) -> None:
    import torch

    kern = make_backend("torch", setup)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        _torch_warm_up(pairs[0], setup)
        fwd, bwd, stk, srch = [], [], [], []
        for s, c in pairs:
            st = kern.stack(s, c)
            stk.append(_time(lambda s=s, c=c: kern.stack(s, c)))
            srch.append(_time(lambda st=st: st.search(None, False)))
            fwd.append(_time(lambda s=s, c=c: kern.stack(s, c).search(None, False)))
            sg, cg = _torch_image(s), _torch_image(c)
            # the protocol has no gradients: the torch functions directly
            bwd.append(_time(lambda sg=sg, cg=cg: _torch_forward_backward(sg, cg, setup)))
        out["torch_stack_ms"] = float(np.median(stk))
        out["torch_search_ms"] = float(np.median(srch))
        out["torch_total_ms"] = float(np.median(fwd))
        out["torch_forward_backward_ms"] = float(np.median(bwd))
    finally:
        torch.set_num_threads(threads)


SOFT_T = 0.05  # soft-min temperature of the torch per-thread figures (both levels)


def _torch_image(image: np.ndarray):
    """float32 ``[h, w, c]`` -> a contiguous torch tensor ``[1, c, h, w]`` (shares the memory)."""
    import torch

    return torch.from_numpy(image).permute(2, 0, 1)[None].contiguous()


def _torch_forward_backward(sg, cg, setup: BackendSetup, temperature: float | None = None) -> None:
    """Stack, search (hard, or soft min at ``temperature``) and the backward of the best score with
    respect to both images ``[1, c, h, w]``."""
    from vpr.holistic.backends import torch_planes as tp
    from vpr.holistic.backends import torch_search as ts

    a, b = sg.clone().requires_grad_(True), cg.clone().requires_grad_(True)
    stack = tp.scale_plane_stack(a, b, setup.tables)
    score = ts.search(stack, setup.template, N_ALPHA, N_PSI, None, temperature)[2]
    score.sum().backward()


def _torch_warm_up(pair: tuple[np.ndarray, np.ndarray], setup: BackendSetup) -> None:
    """One untimed stack, search and forward + backward (hard and soft) on the current thread count,
    so that the timings exclude first-call costs (lookup tables built and cached per template,
    buffers, any kernel ``torch.compile`` builds on first use): they measure the steady state a
    training run sees from its second batch on."""
    sg, cg = _torch_image(pair[0]), _torch_image(pair[1])
    for temperature in (None, SOFT_T):
        _torch_forward_backward(sg, cg, setup, temperature)


def _torch_per_thread(pairs, setup: BackendSetup, out: dict) -> None:
    """Torch on one thread in CPU time: stack, hard search, forward + backward of the best score, and
    the soft-min search (temperature :data:`SOFT_T`) with its forward + backward (issue 16)."""
    import torch

    from vpr.holistic.backends import torch_planes as tp
    from vpr.holistic.backends import torch_search as ts

    tables, template = setup.tables, setup.template
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        _torch_warm_up(pairs[0], setup)
        out["torch_cpu_path"] = "native float kernels" if tp.native_enabled() else "eager torch"
        rows = []
        for s, c in pairs:
            sg, cg = _torch_image(s), _torch_image(c)
            with torch.no_grad():
                st = tp.scale_plane_stack(sg, cg, tables)
                row = [_time(lambda sg=sg, cg=cg: tp.scale_plane_stack(sg, cg, tables), 2)]
                row += [_time(lambda st=st, t=t: ts.search(st, template, N_ALPHA, N_PSI, None, t), 2)
                        for t in (None, SOFT_T)]  # fmt: skip
            row += [_time(lambda sg=sg, cg=cg: _torch_forward_backward(sg, cg, setup), 2),
                    _time(lambda sg=sg, cg=cg: _torch_forward_backward(sg, cg, setup, SOFT_T), 1)]
            rows.append(row)
        med = np.median(np.array(rows), 0)
        keys = ("stack", "search", "soft_search", "forward_backward", "soft_forward_backward")
        for key, v in zip(keys, med, strict=True):
            out[f"torch_thread_{key}_ms"] = float(v)
        out["torch_soft_vs_hard"] = (
            out["torch_thread_soft_forward_backward_ms"] / out["torch_thread_forward_backward_ms"]
        )
    finally:
        torch.set_num_threads(threads)


def format_torch_report(fig: dict) -> str:
    """The per-thread torch lines of :func:`run_benchmark` (CPU time, issue 16's targets); each
    figure in ms and, in brackets, in yardsticks (the keys ``*_yardsticks`` of ``fig``)."""

    def ms(name: str) -> str:
        return f"{fig[f'torch_thread_{name}_ms']:.1f} [{fig[f'torch_thread_{name}_yardsticks']:.1f}]"

    return (f"torch ({fig['torch_cpu_path']}), one thread, CPU ms per pair [yardsticks]: "
            f"stack {ms('stack')}, search {ms('search')}, "
            f"forward+backward {ms('forward_backward')} (target <= 10 ms); soft min T={SOFT_T}: search "
            f"{ms('soft_search')}, forward+backward {ms('soft_forward_backward')} "
            f"({fig['torch_soft_vs_hard']:.1f}x the hard one)")  # fmt: skip

def _numpy(pairs, setup: BackendSetup, out: dict) -> None:
    kern = make_backend("numpy", setup)
    stack, search = [], []
    for s, c in pairs:
        st = kern.stack(s, c)
        stack.append(_time(lambda s=s, c=c: kern.stack(s, c)))
        search.append(_time(lambda st=st: st.search(None, False)))
    out["numpy_stack_ms"] = float(np.median(stack))
    out["numpy_search_ms"] = float(np.median(search))
    out["numpy_total_ms"] = out["numpy_stack_ms"] + out["numpy_search_ms"]


def run_benchmark(
    pairs: int = 10, maps: int = 1000, threads: int = 2, seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Run every phase; return a flat dict of figures (ms per pair, pairs/s, ratios to numpy, to the
    yardstick and to WarpingSIMD).

    Args:
        pairs: number of image pairs timed per backend (medians are reported).
        maps: map images in the batch measurement; threads: its thread count.
        seed: seed of the generated pairs.
        progress: called with a line before each phase (the CLI prints it to stderr).
    """
    if pairs < 1 or maps < 1 or threads < 1:
        raise ValueError(f"pairs, maps and threads must be >= 1, got {pairs}, {maps}, {threads}")
    say = progress or (lambda line: None)
    elev = get_format("pano288").edge_filtered().elevations
    scales = minwarping_scales()
    setup = BackendSetup(elev, 288, 1, scales, "nsad", build_template(288, scales), N_ALPHA, N_PSI)
    raw = bench_pairs(pairs, seed)
    pre = [(edge_filter(s), edge_filter(c)) for s, c in raw]
    out: dict = {"pairs": pairs, "width": 288, "height": 48, "n_alpha": N_ALPHA, "n_psi": N_PSI,
                 "n_planes": scales.n_planes, "compass_keep_psi": KEEP_PSI}
    phases = [
        ("yardstick", lambda: out.update(yardstick_ms=yardstick_ms(seed=seed))),
        ("native stack and search", lambda: _native(pre, setup, out)),
        ("offermann preset", lambda: _offermann(raw, out)),
        (f"native batch, {maps} maps on {threads} threads", lambda: _batch(pre, setup, maps, threads, out)),
        ("torch", lambda: _torch(pre, setup, out)),
        ("torch, one thread", lambda: _torch_per_thread(pre, setup, out)),
        ("numpy reference", lambda: _numpy(pre, setup, out)),
        ("yardstick again", lambda: out.update(yardstick_end_ms=yardstick_ms(seed=seed))),
    ]
    for i, (name, run) in enumerate(phases, 1):
        say(f"[{i}/{len(phases)}] {name}")
        run()
    ref = out["numpy_total_ms"]
    for key in ("native_total_ms", "native_compass_total_ms", "torch_total_ms", "torch_forward_backward_ms"):
        out[key.replace("_ms", "_vs_numpy")] = out[key] / ref
    out["native_stack_vs_numpy"] = out["native_stack_ms"] / out["numpy_stack_ms"]
    out["native_search_vs_numpy"] = out["native_search_ms"] / out["numpy_search_ms"]
    # the in-run reference: the mean of the yardstick before and after (the load may change)
    yard = out["yardstick_ms"] = 0.5 * (out["yardstick_ms"] + out.pop("yardstick_end_ms"))
    for key in [k for k in out if k.endswith("_ms") and k != "yardstick_ms"]:
        out[key[:-3] + "_yardsticks"] = out[key] / yard
    ws = WARPINGSIMD_YARDSTICKS
    out["native_total_vs_warpingsimd"] = out["native_total_yardsticks"] / ws["single"]
    out["native_compass_total_vs_warpingsimd"] = out["native_compass_total_yardsticks"] / ws["compass"]
    out["offermann_vs_warpingsimd"] = out["offermann_yardsticks"] / ws["double_fine"]
    out["batch_pairs_per_yardstick"] = out["batch_pairs_per_s"] * yard / 1e3
    out["batch_cpu_pairs_per_yardstick"] = out["batch_pairs_per_cpu_s"] * yard / 1e3
    out["batch_compass_pairs_per_yardstick"] = out["batch_compass_pairs_per_s"] * yard / 1e3
    return out


def format_report(fig: dict) -> str:
    """Human-readable table of :func:`run_benchmark`'s figures."""
    rows = [
        ("native stack", "native_stack_ms", "native_stack_vs_numpy", None),
        ("native search (full)", "native_search_ms", "native_search_vs_numpy", None),
        ("native total (full)", "native_total_ms", "native_total_vs_numpy", "native_total_vs_warpingsimd"),
        ("native total (compass 0.3)", "native_compass_total_ms", "native_compass_total_vs_numpy",
         "native_compass_total_vs_warpingsimd"),
        ("offermann (symmetric + fine)", "offermann_ms", None, "offermann_vs_warpingsimd"),
        ("torch stack", "torch_stack_ms", None, None),
        ("torch search", "torch_search_ms", None, None),
        ("torch forward", "torch_total_ms", "torch_total_vs_numpy", None),
        ("torch forward+backward", "torch_forward_backward_ms", "torch_forward_backward_vs_numpy", None),
        ("numpy stack", "numpy_stack_ms", None, None),
        ("numpy search", "numpy_search_ms", None, None),
        ("numpy total", "numpy_total_ms", None, None),
    ]
    ws = WARPINGSIMD_YARDSTICKS
    lines = [f"MinWarping 288x48, {fig['n_alpha']}x{fig['n_psi']}, {fig['n_planes']} planes, "
             f"{fig['pairs']} pairs, one core (CPU time); native ISA {fig['native_isa']}",
             f"yardstick (in-run reference): {fig['yardstick_ms']:.3f} ms; WarpingSIMD = "
             f"{ws['single']:.2f} / {ws['compass']:.2f} / {ws['double_fine']:.2f} yardsticks "
             "(single / compass 0.3 / double + fine search)",
             f"{'phase':<30}{'ms/pair':>10}{'x yard':>9}{'x numpy':>10}{'x WarpingSIMD':>15}"]
    for label, key, ratio, vs_ws in rows:
        r = f"{fig[ratio]:>10.4f}" if ratio else f"{'1':>10}" if key == "numpy_total_ms" else f"{'':>10}"
        v = f"{fig[vs_ws]:>15.3f}" if vs_ws else ""
        lines.append(f"{label:<30}{fig[key]:>10.3f}{fig[key[:-3] + '_yardsticks']:>9.2f}{r}{v}")
    lines.append(f"native batch: 1 query vs {fig['batch_maps']} maps on {fig['batch_threads']} threads: "
                 f"{fig['batch_pairs_per_s']:.0f} pairs/s full ({fig['batch_pairs_per_yardstick']:.3f} pairs "
                 f"per yardstick; {fig['batch_pairs_per_cpu_s']:.0f} pairs per CPU second), "
                 f"{fig['batch_compass_pairs_per_s']:.0f} pairs/s compass 0.3 "
                 f"({fig['batch_compass_pairs_per_yardstick']:.3f} pairs per yardstick)")
    lines.append(format_torch_report(fig))
    return "\n".join(lines)
