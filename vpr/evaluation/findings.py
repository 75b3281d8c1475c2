"""The papers' qualitative findings, checked on our results (computed, never asserted).

Each check returns a :class:`Finding` with ``holds`` True / False (None when the data cannot
decide, e.g. a method or kind of pairs is missing) and the numbers it was decided on. The criteria
are stated in the evidence text so that a reader can disagree with them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from vpr.metrics.pose import bin_by_distance, summarize

__all__ = ["Finding", "pose_findings", "vpr_findings"]

DEG = 180.0 / np.pi


@dataclass(frozen=True)
class Finding:
    """One qualitative finding of a paper and whether it holds here."""

    id: str
    text: str
    source: str
    holds: bool | None
    evidence: str


def _ref(reference: list[dict], fid: str) -> tuple[str, str]:
    for f in reference:
        if f.get("id") == fid:
            return str(f.get("text", fid)), str(f.get("source", ""))
    return fid, ""


def _finding(reference: list[dict], fid: str, holds: bool | None, evidence: str) -> Finding:
    text, source = _ref(reference, fid)
    return Finding(fid, text, source, holds, evidence)


def pose_findings(runs: Mapping[str, Mapping[str, object]], minwarping: str | None, compass: str | None,
                  reference: list[dict], bin_width: float, min_bin_count: int) -> list[Finding]:
    """Check paper 001's findings on the pose runs.

    Args:
        runs: method -> kind -> :class:`vpr.evaluation.pose.PoseRun`.
        minwarping: name of the MinWarping method the findings are about (None: undecidable).
        compass: name of a Visual Compass method (for the orientation comparison), or None.
        reference: the ``findings`` list of the paper reference YAML.
        bin_width, min_bin_count: the binning of the protocol.
    """
    out: list[Finding] = []
    mw = runs.get(minwarping or "", {})
    same, cross = mw.get("same"), mw.get("cross")
    if same is None:
        return [_finding(reference, f.get("id", ""), None, "no MinWarping same-database run")
                for f in reference]
    d, b = same.distance, same.bearing_error * DEG
    o = same.orientation_error * DEG
    bins_b = bin_by_distance(d, b, bin_width, min_bin_count)
    bins_o = bin_by_distance(d, o, bin_width, min_bin_count)
    ok_b = bins_b.median < 5.0
    ok_o = bins_o.median < 5.0
    frac = float(np.mean(np.r_[ok_b, ok_o])) if ok_b.size + ok_o.size else float("nan")
    out.append(_finding(reference, "median_below_5deg", bool(frac > 0.5) if np.isfinite(frac) else None,
                        f"{minwarping}: {100 * frac:.0f}% of the distance bins (orientation and bearing, "
                        f">= {min_bin_count} pairs) have a median below 5 deg (criterion: more than half)"))
    if bins_b.centers.size >= 3:
        inner = float(np.min(bins_b.p95[1:-1]))
        ends = max(float(bins_b.p95[0]), float(bins_b.p95[-1]))
        out.append(_finding(reference, "tails_grow_at_range", bool(ends >= 1.5 * inner),
                            f"bearing p95: {bins_b.p95[0]:.1f} deg in the first bin, {bins_b.p95[-1]:.1f} "
                            f"in the last, {inner:.1f} at least in between (criterion: an end bin "
                            f">= 1.5x the smallest inner bin)"))
    else:
        out.append(_finding(reference, "tails_grow_at_range", None, "fewer than 3 distance bins"))
    valid = np.isfinite(b)
    split = float(np.median(d[valid])) if valid.any() else float("nan")
    near = summarize(b[valid & (d <= split)]).median
    far = summarize(b[valid & (d > split)]).median
    holds = bool(far > near) if np.isfinite(near) and np.isfinite(far) else None
    out.append(_finding(reference, "errors_grow_with_distance", holds,
                        f"median bearing error {near:.2f} deg up to {split:.2f} m (the median distance), "
                        f"{far:.2f} deg beyond"))
    if cross is None:
        for fid in ("daynight_mean_far_above_median", "daynight_worse_than_same", "daynight_failures"):
            out.append(_finding(reference, fid, None, "no day/night pairs in the dataset"))
    else:
        cs, ss = summarize(cross.bearing_error * DEG), summarize(b)
        r_cross, r_same = cs.mean / cs.median, ss.mean / ss.median
        out.append(_finding(reference, "daynight_mean_far_above_median",
                            bool(r_cross >= 2.0 and r_cross > r_same),
                            f"day/night bearing mean {cs.mean:.2f} vs median {cs.median:.2f} deg (ratio "
                            f"{r_cross:.2f}; same database {r_same:.2f}; criterion: ratio >= 2 and above "
                            f"the same-database ratio; paper 13.02/4.02 = 3.24)"))
        co = summarize(cross.orientation_error * DEG)
        so = summarize(o)
        worse = cs.median > ss.median and cs.mean > ss.mean and co.mean > so.mean
        out.append(_finding(reference, "daynight_worse_than_same", bool(worse),
                            f"bearing median/mean {ss.median:.2f}/{ss.mean:.2f} deg same vs "
                            f"{cs.median:.2f}/{cs.mean:.2f} day/night; orientation mean {so.mean:.2f} vs "
                            f"{co.mean:.2f}"))
        fail_c = float(np.nanmean(cross.bearing_error * DEG > 90.0)) if cs.count else float("nan")
        fail_s = float(np.mean(b[valid] > 90.0)) if valid.any() else float("nan")
        out.append(_finding(reference, "daynight_failures", bool(fail_c > 0),
                            f"{100 * fail_c:.1f}% of day/night pairs have a bearing error above 90 deg "
                            f"(same database: {100 * fail_s:.1f}%)"))
    cp = runs.get(compass or "", {})
    if not cp:
        out.append(_finding(reference, "minwarping_beats_compass_orientation", None, "no compass method"))
    else:
        parts, wins = [], []
        for kind in ("same", "cross"):
            if kind in cp and kind in mw:
                a = summarize(mw[kind].orientation_error * DEG).median
                c = summarize(cp[kind].orientation_error * DEG).median
                wins.append(a < c)
                parts.append(f"{kind}: {a:.2f} vs {c:.2f} deg")
        out.append(_finding(reference, "minwarping_beats_compass_orientation",
                            bool(all(wins)) if wins else None,
                            f"median orientation error {minwarping} vs {compass}: " + "; ".join(parts)))
    return out


#: PR AUC differences below this are ties (equal as printed; e.g. both at the ceiling of 1.00)
AUC_TIE = 0.005


def _lower_for_most(a: list[float], b: list[float]) -> bool | None:
    """Whether ``a`` is lower than ``b`` for most methods that tell the two apart: methods whose
    values tie (:data:`AUC_TIE`, e.g. both 1.00) are no evidence either way; None if all tie."""
    diff = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    decided = diff[np.abs(diff) >= AUC_TIE]
    return bool(np.mean(decided < 0) > 0.5) if decided.size else None


def vpr_findings(auc: Mapping[str, Mapping[str, Mapping[int, float]]], subset_kinds: Mapping[str, str],
                 similarity: Mapping[str, Mapping[str, np.ndarray]], pairs: Mapping[str, str],
                 reference: list[dict]) -> list[Finding]:
    """Check paper 000's findings on the PR AUC table.

    Args:
        auc: method -> subset -> subsampling factor -> PR AUC.
        subset_kinds: subset -> ``"illumination"``, ``"tilt"``, ``"rearranged"`` or ``"other"``.
        similarity: method -> ``{"centers", "mean", "std"}`` similarity over distance.
        pairs: role -> method name: ``compass_ef``, ``compass_raw``, ``minwarping_ef``,
            ``minwarping_raw`` (missing roles make the findings that need them undecidable).
        reference: the ``findings`` list of the paper reference YAML.
    """
    def mean_auc(method: str | None, kind: str | None = None, factor: int | None = None) -> float:
        vals = [v for s, per in auc.get(method or "", {}).items()
                if kind is None or subset_kinds.get(s) == kind
                for f, v in per.items() if (factor is None or f == factor) and np.isfinite(v)]
        return float(np.mean(vals)) if vals else float("nan")

    out: list[Finding] = []
    methods = list(auc)
    ill = [mean_auc(m, "illumination") for m in methods]
    rea = [mean_auc(m, "rearranged") for m in methods]
    if methods and all(np.isfinite(ill)) and all(np.isfinite(rea)):
        ev = "; ".join(f"{m}: {i:.2f} vs {r:.2f}" for m, i, r in zip(methods, ill, rea, strict=True))
        out.append(_finding(reference, "illumination_harder_than_rearranged", _lower_for_most(ill, rea),
                            f"mean PR AUC illumination vs rearranged subsets: {ev} (criterion: lower for "
                            f"most methods that tell them apart; ties are no evidence)"))
    else:
        out.append(_finding(reference, "illumination_harder_than_rearranged", None,
                            "the dataset lacks illumination or rearranged subsets"))
    factors = sorted({f for per in auc.values() for s in per.values() for f in s})
    if len(factors) >= 2:
        fine = [mean_auc(m, factor=factors[0]) for m in methods]
        coarse = [mean_auc(m, factor=factors[-1]) for m in methods]
        ev = "; ".join(f"{m}: {a:.2f} vs {c:.2f}" for m, a, c in zip(methods, fine, coarse, strict=True))
        out.append(_finding(reference, "finer_grid_harder", _lower_for_most(fine, coarse),
                            f"mean PR AUC at {factors[0]}x vs {factors[-1]}x subsampling: {ev}"))
    else:
        out.append(_finding(reference, "finer_grid_harder", None, "a single grid spacing"))
    upright = [mean_auc(m, "illumination") for m in methods]
    tilt = [mean_auc(m, "tilt") for m in methods]
    if methods and all(np.isfinite(tilt)) and all(np.isfinite(upright)):
        ev = "; ".join(f"{m}: {t:.2f} vs {u:.2f}" for m, t, u in zip(methods, tilt, upright, strict=True))
        out.append(_finding(reference, "tilt_is_hard", _lower_for_most(tilt, upright),
                            f"mean PR AUC tilt vs upright illumination subsets: {ev}"))
    else:
        lacking = [k for k, v in (("tilt", tilt), ("illumination (upright)", upright))
                   if not all(np.isfinite(v))]  # fmt: skip
        out.append(_finding(reference, "tilt_is_hard", None,
                            f"no {' and no '.join(lacking) if lacking else 'tilt'} subsets to compare"))
    ce, me = pairs.get("compass_ef"), pairs.get("minwarping_ef")
    ct, mt = mean_auc(ce, "tilt"), mean_auc(me, "tilt")
    if ce is None or me is None:
        tilt_ev = "needs a compass and a MinWarping method, both with edge filtering"
    else:
        tilt_ev = f"mean PR AUC on tilt subsets: {ce} {ct:.2f}, {me} {mt:.2f}"
    out.append(_finding(reference, "compass_tilt_tolerance",
                        bool(ct > mt) if np.isfinite(ct) and np.isfinite(mt) else None, tilt_ev))
    parts, wins = [], []
    for ef, raw in ((ce, pairs.get("compass_raw")), (me, pairs.get("minwarping_raw"))):
        a, r = mean_auc(ef, "illumination"), mean_auc(raw, "illumination")
        if np.isfinite(a) and np.isfinite(r):
            wins.append(a > r)
            parts.append(f"{ef} {a:.2f} vs {raw} {r:.2f}")
    out.append(_finding(reference, "edge_filter_helps_illumination", bool(all(wins)) if wins else None,
                        "mean PR AUC on illumination subsets, EF vs raw: " + ("; ".join(parts) or "n/a")))
    for fid, role in (("similarity_falls_with_distance", "compass_ef"),
                      ("minwarping_neighbour_similarity", "minwarping_ef")):
        s = similarity.get(pairs.get(role) or "")
        if s is None or s["centers"].size < 2:
            out.append(_finding(reference, fid, None, f"no similarity curve for {pairs.get(role)}"))
            continue
        if fid == "similarity_falls_with_distance":
            holds = bool(s["mean"][0] > s["mean"][-1])
            ev = (f"{pairs[role]}: mean similarity {s['mean'][0]:.3f} at {s['centers'][0]:.2f} m, "
                  f"{s['mean'][-1]:.3f} at {s['centers'][-1]:.2f} m")
        else:  # paper: neighbours of the 40 cm grid, i.e. the bins next to 0.4 m
            width = float(np.min(np.diff(s["centers"]))) if s["centers"].size > 1 else 0.05
            near = np.abs(s["centers"] - 0.4) <= 0.5 * width + 1e-9
            if not near.any() or s["centers"][0] > 0.5 * width + 1e-9:
                out.append(_finding(reference, fid, None, f"{pairs[role]}: no samples at 0 and 0.4 m"))
                continue
            at = float(np.max(s["mean"][near]))
            holds = bool(at > s["mean"][0])
            ev = (f"{pairs[role]}: mean similarity {s['mean'][0]:.3f} at the same node vs {at:.3f} "
                  f"at 0.4 m")
        out.append(_finding(reference, fid, holds, ev))
    return out
