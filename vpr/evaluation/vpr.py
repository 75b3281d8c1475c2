"""Visual place recognition evaluation, paper 000 protocol ("Experimental setup", "Metrics").

For every appearance subset, setting and variant pair (map variant, query variant), and every grid
subsampling factor (applied to map and query alike):

1. **retrieval**: the retrieval stage scores every (query, map) pair and keeps the top
   ``retrieval_k`` map images per query (``exhaustive``: every map image);
2. **spatial verification**: each method computes the image distance of the query to each kept
   map image; similarity = ``-distance``;
3. positives are map images at the query's grid node (same ``ix, iy``); PR curves with 100
   thresholds per appearance subset, macro-averaged over variant pairs within a setting, then over
   settings (:mod:`vpr.metrics.retrieval`); Recall@K of each method's ranking of the whole map;
4. with ``bootstrap`` replicates: PR AUC and Recall@K of every (method, subset, spacing) on
   resampled queries (:mod:`vpr.metrics.bootstrap`), paired across methods, for the intervals.

Distances are computed once per variant pair and method on the union of the subsampled node sets,
and every spacing selects its rows and columns from that matrix.

The appearance subsets, variant pairs and the subsampling rule are the dataset reader's
(:meth:`vpr.data.dataset.GridDataset.appearance_subsets`, :func:`vpr.data.dataset.subsample_mask`); this
module selects settings and subsets for an experiment and orders the pairs.
"""

from __future__ import annotations

import time
import zlib
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from vpr.data.dataset import VariantPair
from vpr.data.dataset import subsample_mask as _grid_mask
from vpr.evaluation.config import VprProtocol
from vpr.evaluation.data import ImageTable
from vpr.evaluation.methods import EvalMethod, Retrieval, build_retrieval
from vpr.metrics.bootstrap import QueryRecall, draw_counts, pr_auc_replicates, recall_replicates
from vpr.metrics.retrieval import (
    PRCurve,
    VariantPairScores,
    macro_average,
    pr_curve,
    query_hits,
    recall_at_ks,
    top_k,
)

__all__ = ["VprResults", "evaluate_vpr", "similarity_by_distance", "variant_pairs", "subsample_mask",
           "subset_kind", "SUBSET_ORDER"]

#: report order of the paper's seven subsets (others follow alphabetically)
SUBSET_ORDER = ("illumination", "tilt5-constant", "tilt5-mixed", "tilt10-constant", "tilt10-mixed",
                "rearranged-constant", "rearranged-mixed")


def subset_kind(subset: str) -> str:
    """``illumination``, ``tilt``, ``rearranged`` or ``other`` (for the findings)."""
    for kind in ("illumination", "tilt", "rearranged"):
        if subset.startswith(kind):
            return kind
    return "other"


def _spread(pairs: list[VariantPair], k: int | None) -> list[VariantPair]:
    """At most ``k`` pairs, evenly spread over the reader's order (all when ``k`` is None)."""
    if k is None or len(pairs) <= k:
        return pairs
    return [pairs[int(i)] for i in np.round(np.linspace(0, len(pairs) - 1, k))]


def variant_pairs(images: ImageTable, split: str | None, subsets: tuple[str, ...] | None,
                  max_per_setting: int | None) -> tuple[list[VariantPair], dict[str, str]]:
    """Variant pairs of the selected settings, grouped into appearance subsets.

    Args:
        images: the dataset's images of one format.
        split: only settings of this split (None: all).
        subsets: only these subsets (None: all that occur); names not in the dataset raise
            ``ValueError`` listing those that are.
        max_per_setting: at most this many pairs per (subset, setting), evenly spread over the
            reader's order (first and last included); None = all (the paper).

    Returns:
        ``(pairs, kinds)``: the pairs (subset order, then setting, then the reader's order) and
        subset -> kind (:func:`subset_kind`) for the evaluated subsets.
    """
    settings = images.split_settings(split)
    if not settings:
        raise ValueError(f"{images.root}: no settings of split {split!r} with {images.fmt.name} images; "
                         f"settings: {', '.join(images.settings)}")
    found: dict[str, list[VariantPair]] = {}
    for setting in settings:
        present = set(images.variants(setting))
        for sub, lst in images.dataset.appearance_subsets(setting).items():
            lst = [p for p in lst if p.map in present and p.query in present]
            if lst:
                found.setdefault(sub, []).extend(_spread(lst, max_per_setting))
    if subsets is not None:
        unknown = [s for s in subsets if s not in found]
        if unknown:
            raise ValueError(f"vpr.subsets: {unknown} not in this dataset; subsets present: "
                             f"{', '.join(sorted(found)) or 'none'}")
    names = [s for s in SUBSET_ORDER if s in found] + sorted(s for s in found if s not in SUBSET_ORDER)
    names = [s for s in names if subsets is None or s in subsets]
    return [p for s in names for p in found[s]], {s: subset_kind(s) for s in names}


def subsample_mask(images: ImageTable, idx: np.ndarray, factor: int) -> np.ndarray:
    """bool ``[len(idx)]``: the images ``idx`` (one setting) kept by subsampling by ``factor``."""
    idx = np.asarray(idx)
    if idx.size == 0:
        return np.zeros(0, dtype=bool)
    layout = images.dataset.grid(str(images["setting"][idx[0]]))["layout"]
    return _grid_mask(layout, images["ix"][idx], images["iy"][idx], int(factor))


@dataclass
class VprResults:
    """Everything the VPR report needs.

    Attributes:
        auc: method -> subset -> subsampling factor -> PR AUC.
        curves: factor -> subset -> method -> macro-averaged PR curve.
        recall: method -> subset -> factor -> float64 ``[len(recall_ks)]`` macro-averaged Recall@K.
        retrieval_recall: subset -> factor -> Recall@``retrieval_k`` of the retrieval stage (NaN
            for exhaustive retrieval, where it is 1 by construction).
        similarity: subset -> method -> ``{"centers", "mean", "std", "count", "normalized_mean",
            "normalized_std"}`` over capture distance (normalised: the method's similarities of the
            subset min-max scaled to [0, 1] before binning).
        subset_kinds: subset -> ``illumination`` / ``tilt`` / ``rearranged`` / ``other``.
        pair_counts: subset -> setting -> number of variant pairs evaluated.
        spacing_cm: factor -> grid spacing in centimetres after subsampling.
        ms_per_distance: method -> mean wall-clock milliseconds per image distance.
        recall_ks: the K values.
        extras: the methods' and the retrieval stage's report contributions
            (:meth:`EvalMethod.report_extras`), each with ``name`` (method name) and ``role``
            (``method`` / ``retrieval``) added.
        degenerate: subset -> factor -> largest number of grid nodes in a subsampled map, for the
            (subset, factor) cells where no query of any variant pair had a wrong candidate (e.g.
            a map of a single node): their PR AUC and Recall@K are 1 by construction.
        warnings: one sentence per degenerate cell (the report and the console show them).
        bootstrap: method -> subset -> factor -> ``{"pr_auc": float64 [B], "recall": float64
            [B, len(recall_ks)]}``, the replicates of the bootstrap over queries (paired: replicate
            ``b`` of every method resamples the same queries); empty without bootstrap.
        confidence: the confidence level of the intervals drawn from :attr:`bootstrap`.
    """

    auc: dict[str, dict[str, dict[int, float]]]
    curves: dict[int, dict[str, dict[str, PRCurve]]]
    recall: dict[str, dict[str, dict[int, np.ndarray]]]
    retrieval_recall: dict[str, dict[int, float]]
    similarity: dict[str, dict[str, dict[str, np.ndarray]]]
    subset_kinds: dict[str, str]
    pair_counts: dict[str, dict[str, int]]
    spacing_cm: dict[int, float]
    ms_per_distance: dict[str, float]
    recall_ks: tuple[int, ...] = field(default=(1, 5, 10))
    extras: list[dict] = field(default_factory=list)
    degenerate: dict[str, dict[int, int]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    bootstrap: dict[str, dict[str, dict[int, dict[str, np.ndarray]]]] = field(default_factory=dict)
    confidence: float = 0.95


def similarity_by_distance(distance: np.ndarray, similarity: np.ndarray, bin_width: float
                           ) -> dict[str, np.ndarray]:
    """Mean and standard deviation of similarity per capture-distance bin (paper 000 Fig. 19).

    Bins are ``bin_width`` wide and start at 0 (paper: 5 cm); empty bins are left out.

    Returns:
        ``{"centers", "mean", "std", "count"}`` float64 / int64 ``[B]``.
    """
    d = np.asarray(distance, np.float64).ravel()
    s = np.asarray(similarity, np.float64).ravel()
    k = np.floor(d / bin_width + 1e-9).astype(np.int64)
    keys = np.unique(k)
    mean = np.array([s[k == b].mean() for b in keys])
    std = np.array([s[k == b].std() for b in keys])
    count = np.array([(k == b).sum() for b in keys], dtype=np.int64)
    return {"centers": (keys + 0.5) * bin_width, "mean": mean, "std": std, "count": count}


def _positions(images: ImageTable, idx: np.ndarray) -> np.ndarray:
    return np.stack([images["x"][idx], images["y"][idx]], axis=1)


def _evaluate_pair(images: ImageTable, pair: VariantPair, methods: Sequence[EvalMethod],
                   factors: Sequence[int], retrieval: Retrieval, timing: dict[str, list[float]]) -> dict:
    """Distances of one variant pair for every method and factor (see :func:`evaluate_vpr`)."""
    m_all = images.indices(pair.setting, pair.map)
    q_all = images.indices(pair.setting, pair.query)
    masks_m = {f: subsample_mask(images, m_all, f) for f in factors}
    masks_q = {f: subsample_mask(images, q_all, f) for f in factors}
    use_m = np.logical_or.reduce([masks_m[f] for f in factors])
    use_q = np.logical_or.reduce([masks_q[f] for f in factors])
    m_idx, q_idx = m_all[use_m], q_all[use_q]
    maps = images.stack(m_idx)
    queries = images.stack(q_idx)
    pos = ((images["ix"][q_idx][:, None] == images["ix"][m_idx][None, :])
           & (images["iy"][q_idx][:, None] == images["iy"][m_idx][None, :]))
    dist_phys = np.linalg.norm(_positions(images, q_idx)[:, None] - _positions(images, m_idx)[None], axis=2)
    sims = {}
    stacks = {None: (maps, queries)}
    for m in methods:
        if m.input_format not in stacks:  # e.g. the raw fisheye images of the feature methods
            src = images.aligned(m.input_format)
            stacks[m.input_format] = (src.stack(m_idx), src.stack(q_idx))
        m_maps, m_queries = stacks[m.input_format]
        t0 = time.perf_counter()
        d = np.stack([m.distances(q, m_maps) for q in m_queries])
        timing[m.name].append((time.perf_counter() - t0) * 1e3 / max(d.size, 1))
        sims[m.name] = -d
    r_sim = retrieval.similarity(queries, maps)
    nodes = images["ix"][m_idx].astype(np.int64) * 1_000_003 + images["iy"][m_idx]
    return {"m_sel": {f: masks_m[f][use_m] for f in factors}, "m_nodes": nodes,
            "q_sel": {f: masks_q[f][use_q] for f in factors},
            "pos": pos, "dist": dist_phys, "sims": sims, "r_sim": r_sim}


def evaluate_vpr(images: ImageTable, methods: Sequence[EvalMethod], protocol: VprProtocol,
                 progress: bool = True, seed: int = 0) -> VprResults:
    """Run the paper 000 protocol for every method (see the module docstring); ``seed`` drives the
    bootstrap (the same seed gives the same intervals)."""
    for m in methods:
        if not m.gives_distances:
            raise ValueError(f"method {m.name!r} computes no image distances (needed by the VPR protocol)")
    pairs, kinds = variant_pairs(images, protocol.split, protocol.subsets, protocol.max_pairs_per_setting)
    if not pairs:
        raise ValueError(f"{images.root}: no variant pairs to evaluate (split {protocol.split!r}, "
                         f"subsets {protocol.subsets})")
    retrieval = build_retrieval(protocol.retrieval, images.fmt)
    factors = list(protocol.subsampling)
    k_ret = protocol.retrieval_k
    scores: dict = defaultdict(list)       # (method, subset, factor) -> [VariantPairScores]
    recalls: dict = defaultdict(list)      # (method, subset, factor) -> [QueryRecall]
    r_recalls: dict = defaultdict(list)    # (subset, factor) -> [(setting, recall)]
    simdist: dict = defaultdict(list)      # (subset, method) -> [(distance, similarity)]
    timing: dict[str, list[float]] = {m.name: [] for m in methods}
    counts: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    informative: dict[tuple[str, int], bool] = {}  # (subset, factor) -> some query had a wrong candidate
    map_nodes: dict[tuple[str, int], int] = defaultdict(int)  # (subset, factor) -> most nodes in a map
    for pair in tqdm(pairs, desc="variant pairs", unit="pair", disable=not progress, mininterval=1.0):
        r = _evaluate_pair(images, pair, methods, factors, retrieval, timing)
        counts[pair.subset][pair.setting] += 1
        for f in factors:
            qs, ms = r["q_sel"][f], r["m_sel"][f]
            pos = r["pos"][np.ix_(qs, ms)]
            if not pos.any():
                continue
            rs = r["r_sim"][np.ix_(qs, ms)]
            cand = np.ones_like(pos)
            if k_ret is not None and not retrieval.exhaustive:
                cand = np.zeros_like(pos)
                np.put_along_axis(cand, top_k(rs, k_ret), True, axis=1)
                r_recalls[(pair.subset, f)].append((pair.setting, float(recall_at_ks(rs, pos, [k_ret])[0])))
            key = (pair.subset, f)
            informative[key] = informative.get(key, False) or bool((cand & ~pos).any())
            map_nodes[key] = max(map_nodes[key], int(np.unique(r["m_nodes"][ms]).size))
            for name, sim in r["sims"].items():
                s = sim[np.ix_(qs, ms)]
                scores[(name, pair.subset, f)].append(VariantPairScores.from_matrix(
                    pair.setting, s, pos, cand, name=f"{pair.map}->{pair.query}"))
                recalls[(name, pair.subset, f)].append(
                    QueryRecall(pair.setting, *query_hits(s, pos, protocol.recall_ks)))
        f0 = factors[int(np.argmin(factors))]
        sel = np.ix_(r["q_sel"][f0], r["m_sel"][f0])
        for name, sim in r["sims"].items():
            simdist[(pair.subset, name)].append((r["dist"][sel].ravel(), sim[sel].ravel()))
    auc: dict = defaultdict(lambda: defaultdict(dict))
    curves: dict = defaultdict(lambda: defaultdict(dict))
    recall: dict = defaultdict(lambda: defaultdict(dict))
    for (name, subset, f), lst in scores.items():
        c = pr_curve(lst, protocol.n_thresholds)
        curves[f][subset][name] = c
        auc[name][subset][f] = c.auc()
        rec = recalls[(name, subset, f)]
        per_pair = np.stack([r.recall() for r in rec])
        recall[name][subset][f] = macro_average(per_pair, [r.setting for r in rec])
    r_rec = {s: {f: float(macro_average([v for _, v in lst], [st for st, _ in lst]))
                 for (s2, f), lst in r_recalls.items() if s2 == s} for s in kinds}
    similarity: dict = defaultdict(dict)
    for (subset, name), parts in simdist.items():
        d = np.concatenate([p[0] for p in parts])
        s = np.concatenate([p[1] for p in parts])
        stats = similarity_by_distance(d, s, protocol.similarity_bin)
        span = float(s.max() - s.min())
        scaled = (s - s.min()) / span if span > 0 else np.zeros_like(s)
        norm = similarity_by_distance(d, scaled, protocol.similarity_bin)
        stats.update(normalized_mean=norm["mean"], normalized_std=norm["std"])
        similarity[subset][name] = stats
    base = _grid_spacing(images, pairs[0].setting)
    spacing_cm = {f: round(100 * base * f, 1) for f in factors}
    degenerate: dict = defaultdict(dict)
    warnings = []
    for (subset, f), ok in informative.items():
        if not ok:
            n = map_nodes[(subset, f)]
            degenerate[subset][f] = n
            what = "a single grid node" if n == 1 else f"at most {n} grid nodes"
            warnings.append(
                f"subset {subset!r} at {spacing_cm[f]:g} cm spacing is degenerate: every map holds "
                f"{what} and no query has a wrong candidate, so its PR AUC and Recall@K are 1 by "
                f"construction, not a measurement (use a finer spacing or a larger grid)")
    return VprResults(
        auc=_plain(auc), curves=_plain(curves), recall=_plain(recall), retrieval_recall=r_rec,
        similarity=_plain(similarity), subset_kinds=kinds, pair_counts=_plain(counts),
        spacing_cm=spacing_cm,
        ms_per_distance={k: float(np.mean(v)) if v else float("nan") for k, v in timing.items()},
        recall_ks=tuple(protocol.recall_ks), extras=_extras(methods, retrieval, protocol.retrieval.name),
        degenerate=_plain(degenerate), warnings=warnings,
        bootstrap=_bootstrap(scores, recalls, protocol, seed), confidence=protocol.confidence)


def _bootstrap(scores: dict, recalls: dict, protocol: VprProtocol, seed: int) -> dict:
    """Bootstrap replicates of every (method, subset, factor) cell (see :attr:`VprResults.bootstrap`).

    The counts of a (subset, factor) cell depend on ``seed``, the cell's name and its pairs' query
    numbers only, so every method of the cell is resampled alike (paired replicates).
    """
    out: dict = defaultdict(lambda: defaultdict(dict))
    if protocol.bootstrap == 0:
        return {}
    cells: dict[tuple[str, int], np.ndarray] = {}
    for (name, subset, f), pairs in scores.items():
        key = (subset, f)
        if key not in cells:
            cell_seed = (int(seed) * 1_000_003 + zlib.crc32(f"{subset}|{f}".encode())) % 2**63
            cells[key] = draw_counts([p.n_queries for p in pairs], protocol.bootstrap, cell_seed)
        counts = cells[key]
        out[name][subset][f] = {"pr_auc": pr_auc_replicates(pairs, counts, protocol.n_thresholds),
                                "recall": recall_replicates(recalls[(name, subset, f)], counts)}
    return _plain(out)


def _extras(methods: Sequence[EvalMethod], retrieval: Retrieval, retrieval_name: str) -> list[dict]:
    """The report contributions of ``methods`` and ``retrieval`` (see :attr:`VprResults.extras`)."""
    out = []
    for role, name, obj in [("method", m.name, m) for m in methods] + [("retrieval", retrieval_name,
                                                                        retrieval)]:
        item = obj.report_extras()
        if item:
            out.append({**item, "name": name, "role": role})
    return out


def _grid_spacing(images: ImageTable, setting: str) -> float:
    return float(images.dataset.grid(setting).get("spacing", float("nan")))


def _plain(d):
    """defaultdicts -> dicts (recursively)."""
    return {k: _plain(v) for k, v in d.items()} if isinstance(d, dict) else d
