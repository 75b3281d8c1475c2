"""Figures of the trained models for the ``offermann-vpr`` report (paper 000 Fig. 13, 16, 18).

- :func:`preprocessing_figure` (Fig. 16 / 18): one grid node of a setting under several variants;
  rows = the raw panorama, the edge filter (scaled to [0, 1]) and the output of each hybrid model's
  CNN shown as RGB (its three channels as red, green, blue).
- :func:`retrieval_recall_figure` (Fig. 13): recall@K for K = 1..30 on the validation split
  (upright, 20 cm) of a trained retrieval run with and without circular padding (the same weights,
  padding switched), values at K = 10 in the legend.

Both return the figures' numbers as a dict and write a PNG (matplotlib, Agg backend).
:func:`report_sections` is the report hook of :mod:`vpr.learning.hybrid.evaluation`: it draws both for the
evaluated runs and adds the PR AUC table of the hybrids beside their edge-filtering baselines.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vpr.learning.images import load_split
from vpr.learning.runs import atomic_write_bytes

__all__ = ["preprocessing_figure", "retrieval_recall_figure", "report_sections"]


def _save(fig, path: Path) -> None:
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(Path(path), buf.getvalue())


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def preprocessing_figure(
    dataset: str | Path,
    runs: Mapping[str, str | Path],
    out: str | Path,
    setting: str | None = None,
    variants: Sequence[str] | None = None,
    split: str = "test",
) -> dict[str, Any]:
    """Raw image, edge filter and CNN outputs (RGB) of one node under several upright variants.

    Args:
        dataset: dataset folder; runs: label -> hybrid run folder (or checkpoint).
        out: PNG path; setting: default the split's first setting; variants: default its upright ones
            (named ones may be tilted; an unknown name raises ``ValueError`` listing the setting's).

    Returns:
        ``{"setting", "node", "variants", "rows"}``.
    """
    from vpr.learning.hybrid.train import load_hybrid

    images = load_split(dataset, split)
    setting = setting or next(iter(images.spacing))
    in_setting = images.setting == setting
    sel = in_setting & images.upright
    if not sel.any():
        raise ValueError(f"no upright images of setting {setting!r} in split {split!r}")
    if variants is None:
        names = list(dict.fromkeys(images.variant[sel]))
    else:  # named variants may be tilted ones (the node is still chosen among the upright images)
        names, known = list(variants), list(dict.fromkeys(images.variant[in_setting]))
        unknown = [v for v in names if v not in known]
        if unknown:
            raise ValueError(f"preprocessing_figure: variant(s) {unknown} not in setting {setting!r} of "
                             f"split {split!r}; its variants: {known}")  # fmt: skip
    ix = int(np.median(images.ix[sel]))
    iy = int(np.median(images.iy[sel]))
    picks = []
    for v in names:
        hit = np.flatnonzero(in_setting & (images.variant == v) & (images.ix == ix) & (images.iy == iy))
        if hit.size:
            picks.append((v, int(hit[0])))
    raw = images.raw(np.array([i for _, i in picks]))
    rawf = raw.astype(np.float32) / (255.0 if raw.dtype == np.uint8 else 1.0)
    rows: list[tuple[str, np.ndarray]] = [("raw", rawf)]
    edge = np.abs(np.diff(rawf, axis=1))
    edge = edge.mean(-1) if edge.ndim == 4 else edge
    rows.append(("edge filter", edge / max(float(edge.max()), 1e-9)))
    for label, run in runs.items():
        rows.append((label, load_hybrid(run).feature_images(raw)))
    plt = _pyplot()
    fig, axes = plt.subplots(
        len(rows), len(picks), figsize=(3.2 * len(picks), 0.9 * len(rows) + 0.6), squeeze=False
    )
    for r, (label, imgs) in enumerate(rows):
        for c, img in enumerate(imgs):
            ax = axes[r][c]
            ax.imshow(
                np.clip(img, 0, 1),
                cmap="gray" if img.ndim == 2 else None,
                vmin=0,
                vmax=1,
                aspect="auto",
                interpolation="nearest",
            )
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(picks[c][0], fontsize=8)
            if c == 0:
                ax.set_ylabel(label, fontsize=8)
    fig.suptitle(f"{setting}, node ({ix}, {iy}): preprocessing (CNN outputs as RGB)", fontsize=9)
    fig.tight_layout()
    _save(fig, Path(out))
    return {
        "setting": setting,
        "node": [ix, iy],
        "variants": [v for v, _ in picks],
        "rows": [label for label, _ in rows],
    }


def retrieval_recall_figure(
    dataset: str | Path, run: Any, out: str | Path, max_k: int = 30
) -> dict[str, Any]:
    """Recall@K (K = 1..max_k) with and without circular padding on the validation split.

    Args:
        run: a retrieval run folder / checkpoint, a loaded ``RetrievalModel``, or a mapping
            label -> either of them (then every network gets both curves, labelled
            ``"<label>, circular padding"`` / ``"<label>, zero padding"``).

    Returns:
        ``{"k": [...], "<curve>": [...]}`` with curves ``"circular padding"`` and ``"zero padding"``
        for a single run.
    """
    from vpr.learning.validation import validation_recalls

    images = load_split(dataset, "validation")
    runs = dict(run) if isinstance(run, Mapping) else {"": run}
    ks = list(range(1, max_k + 1))
    curves: dict[str, np.ndarray] = {}
    for label, r in runs.items():
        model = _as_retrieval_model(r)
        prefix = f"{label}, " if label else ""
        circular = bool(getattr(model, "conf", {}).get("circular", True))
        curves[f"{prefix}circular padding"] = validation_recalls(model.set_circular(True), images, ks)
        curves[f"{prefix}zero padding"] = validation_recalls(model.set_circular(False), images, ks)
        model.set_circular(circular)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.6 if len(runs) > 1 else 5, 3.4))
    for label, rec in curves.items():
        k10 = rec[min(10, max_k) - 1]
        ax.plot(ks, rec, marker=".", linestyle="--" if label.endswith("zero padding") else "-",
                label=f"{label} (R@10 = {k10:.2f})")  # fmt: skip
    ax.set_xlabel("K")
    ax.set_ylabel("recall@K")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7 if len(runs) > 1 else 8)
    ax.set_title("retrieval on the validation split (upright, 20 cm)", fontsize=9)
    fig.tight_layout()
    _save(fig, Path(out))
    return {"k": ks, **{label: rec.tolist() for label, rec in curves.items()}}


def _as_retrieval_model(run: Any):
    if isinstance(run, str | Path):
        from vpr.learning.retrieval.model import load_retrieval_model

        return load_retrieval_model(run)
    return run


# ----------------------------------------------------------------------------- report hook
def _retrieval_training(params: Mapping[str, Any]) -> str:
    """How the network of a ``cosplace`` entry was obtained: fine-tuned, from scratch or given weights."""
    if params.get("weights"):
        return "given weights, not fine-tuned"
    from vpr.learning.runs import kept_checkpoint, read_checkpoint

    config = read_checkpoint(kept_checkpoint(params["run"]), "retrieval")["config"]
    init = config.get("model", {}).get("init_weights")
    return "fine-tuned" if init else "trained from scratch"


def _retrieval_section(items: Sequence[Mapping[str, Any]], out: Path, dataset: Path) -> list[str]:
    from vpr.learning.hybrid.evaluation import retrieval_model

    nets: dict[tuple[str, str], dict[str, Any]] = {}
    for item in items:
        params = {k: v for k, v in item["params"].items() if k != "circular"}
        key = (str(params.get("run") or ""), str(params.get("weights") or ""))
        nets.setdefault(key, {"params": params, "names": []})["names"].append(
            f"{item['name']} ({item['role']})"
        )
    md = ["## Fig. 13-15 analogue: retrieval recall@K with and without circular padding", ""]
    runs, rows, trainings = {}, [], set()
    for (run, weights), net in nets.items():
        training = _retrieval_training(net["params"])
        trainings.add(training)
        label = f"{Path(run or weights).name}, {training}"
        runs[label] = retrieval_model("cosplace", net["params"])
        rows.append([label, f"`{run or weights}`", ", ".join(net["names"])])
    png = out / "retrieval_recall.png"
    try:
        rec = retrieval_recall_figure(dataset, runs, png)
    except ValueError as err:
        return md + [f"Not drawn: {err}.", ""]
    from vpr.evaluation.report import markdown_table

    k10 = [[label, rec[f"{label}, circular padding"][9], rec[f"{label}, zero padding"][9]] for label in runs]
    md += [f"![retrieval recall@K]({png.name})", "",
           "Analogue of paper 000 Fig. 13-15: recall@K (K = 1..30) of the trained retrieval network on "
           "the validation split (upright images, 20 cm grid, every ordered variant pair, macro-averaged), "
           "with the backbone's convolutions padded circularly along the width and, with the same "
           "weights, with zero padding.", "",
           markdown_table(["Network", "Source", "Used by"], rows), "",
           markdown_table(["Network", "R@10 circular padding", "R@10 zero padding"], k10), ""]  # fmt: skip
    if "fine-tuned" in trainings and len(trainings) > 1:
        md += ["The experiment has both a fine-tuned and a not fine-tuned network, so the figure also "
               "shows the effect of fine-tuning (paper 000 Fig. 14/15).", ""]  # fmt: skip
    else:
        md += [f"Only one kind of retrieval network is available in this experiment "
               f"({', '.join(sorted(trainings))}), so the comparison with and without fine-tuning of "
               f"paper 000 (Fig. 14/15) is not shown; add a `cosplace` method with a run trained from "
               f"scratch and one fine-tuned (`model.init_weights`) to get it.", ""]  # fmt: skip
    return md


def _baseline_section(hybrids: Sequence[Mapping[str, Any]], cfg: Any, results: Any) -> list[str]:
    from vpr.evaluation.intervals import difference_interval, method_groups
    from vpr.evaluation.report import markdown_table

    subsets = list(results.subset_kinds)
    factors = sorted(results.spacing_cm)
    md = ["## Hybrids against their edge-filtering baselines (PR AUC, Fig. 17 layout)", ""]
    rows = []
    names = {h["name"]: h for h in hybrids}
    # one row block per group of hybrid runs (training seeds of one model share a group)
    for g in method_groups(cfg, list(results.auc)):
        if g.members[0] not in names:
            continue
        h = names[g.members[0]]
        label = g.label if len(g.members) == 1 else f"{g.label} (mean of {len(g.members)} runs)"
        base = next((m.name for m in cfg.methods if m.method == h["baseline"]
                     and bool(m.params.get("edge_filter", True))), None)  # fmt: skip
        for f in factors:
            spacing = f"{results.spacing_cm[f]:g}cm"
            hv = [float(np.mean([results.auc.get(m, {}).get(s, {}).get(f, float("nan")) for m in g.members]))
                  for s in subsets]  # fmt: skip
            rows.append([label, spacing, *hv])
            if base is None:
                continue
            bv = [results.auc.get(base, {}).get(s, {}).get(f, float("nan")) for s in subsets]
            rows.append([base, spacing, *bv])
            diff = [difference_interval(results, g.members, [base], s, f) for s in subsets]
            rows.append([f"difference ({g.label} - {base})", spacing,
                         *[d.format() if d is not None else v for d, v in
                           zip(diff, np.subtract(hv, bv).tolist(), strict=True)]])  # fmt: skip
    with_ef = {m.method for m in cfg.methods if bool(m.params.get("edge_filter", True))}
    missing = sorted({h["baseline"] for h in hybrids} - with_ef)
    md += [markdown_table(["Method", "Spacing", *subsets], rows), "",
           "Each hybrid beside the edge-filtering method it builds on (hybrid VC: Visual Compass, "
           "hybrid MW: MinWarping), as in paper 000 Fig. 17; the full table is above. A difference "
           "carries its paired bootstrap interval over queries where the experiment has one; an "
           "interval above 0 means the hybrid is ahead on these queries (it does not cover the "
           "spread over training seeds beyond the runs given)."]  # fmt: skip
    if missing:
        md[-1] += f" No edge-filtering {', '.join(missing)} method in this experiment to compare with."
    return md + [""]


def _preprocessing_section(hybrids: Sequence[Mapping[str, Any]], cfg: Any, out: Path, dataset: Path
                           ) -> list[str]:  # fmt: skip
    png = out / "preprocessing.png"
    split = (cfg.vpr.split if cfg.protocol == "vpr" else cfg.pose.split) or "test"
    md = ["## Fig. 16/18 analogue: CNN outputs of the hybrid models", ""]
    try:
        info = preprocessing_figure(dataset, {h["name"]: h["run"] for h in hybrids}, png, split=split)
    except ValueError as err:
        return md + [f"Not drawn: {err}.", ""]
    return md + [f"![CNN outputs as RGB]({png.name})", "",
                 f"Analogue of paper 000 Fig. 16 and 18: one grid node ({info['setting']}, node "
                 f"{tuple(info['node'])}, split `{split}`) under the variants {', '.join(info['variants'])}; "
                 f"rows: the raw panorama, the edge filter (scaled to [0, 1]) and each hybrid model's CNN "
                 f"output with its three channels shown as red, green and blue.", ""]  # fmt: skip


def report_sections(
    items: Sequence[Mapping[str, Any]], *, cfg: Any, results: Any, out: Path, dataset: Path
) -> list[str]:
    """Report hook of :mod:`vpr.learning.hybrid.evaluation` (see ``vpr.evaluation.report_vpr``).

    ``items``: the ``report_extras`` of the evaluated plug-ins (``type`` ``retrieval``: a CosPlace
    method or retrieval stage with its ``params``; ``hybrid``: a hybrid method with ``run`` and its
    ``baseline`` method kind). Writes ``retrieval_recall.png`` (paper 000 Fig. 13-15 analogue) and
    ``preprocessing.png`` (Fig. 16/18) into ``out`` and returns the Markdown sections, with (VPR
    protocol) the PR AUC table of the hybrids beside their edge-filtering baselines.
    """
    out = Path(out)
    md: list[str] = []
    retrieval = [i for i in items if i["type"] == "retrieval"]
    hybrids = [i for i in items if i["type"] == "hybrid"]
    if retrieval:
        md += _retrieval_section(retrieval, out, Path(dataset))
    if hybrids:
        if cfg.protocol == "vpr":  # the pose report has its own differences (pose intervals)
            md += _baseline_section(hybrids, cfg, results)
        md += _preprocessing_section(hybrids, cfg, out, Path(dataset))
    return md
