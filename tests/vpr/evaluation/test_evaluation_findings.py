"""The report's findings are computed from the results: they flip when the data flips."""

from __future__ import annotations

import numpy as np
import pytest

from vpr.evaluation.findings import pose_findings, vpr_findings
from vpr.evaluation.pose import PoseRun
from vpr.evaluation.vpr import similarity_by_distance

DEG = np.pi / 180.0


def _run(kind: str, bearing_deg: np.ndarray, distance: np.ndarray, orient_deg: np.ndarray | None = None
         ) -> PoseRun:
    n = distance.size
    zeros = np.zeros(n)
    orient = np.zeros(n) if orient_deg is None else orient_deg
    return PoseRun("mw", kind, np.full(n, "db", object), np.arange(n), np.arange(n), bearing_deg * DEG,
                   orient * DEG, zeros, zeros, zeros, distance)


def _by_id(findings):
    return {f.id: f for f in findings}


def test_pose_findings_follow_the_data():
    rng = np.random.default_rng(0)
    d = rng.uniform(0.05, 1.0, 2000)
    growing = _run("same", 1.0 + 5.0 * d + rng.uniform(0, 0.5, d.size), d)
    heavy = rng.uniform(4, 12, d.size)
    heavy[:300] = 150.0  # day/night failures inflate the mean
    cross = _run("cross", heavy, d, orient_deg=np.full(d.size, 3.0))
    f = _by_id(pose_findings({"mw": {"same": growing, "cross": cross}}, "mw", None, [], 0.1, 20))
    assert f["errors_grow_with_distance"].holds is True
    assert f["daynight_mean_far_above_median"].holds is True
    assert f["daynight_failures"].holds is True
    assert f["daynight_worse_than_same"].holds is True
    assert f["minwarping_beats_compass_orientation"].holds is None  # no compass: undecided
    shrinking = _run("same", 10.0 - 5.0 * d, d)
    mild = _run("cross", rng.uniform(0, 4, d.size), d)
    f = _by_id(pose_findings({"mw": {"same": shrinking, "cross": mild}}, "mw", None, [], 0.1, 20))
    assert f["errors_grow_with_distance"].holds is False
    assert f["daynight_mean_far_above_median"].holds is False
    assert f["daynight_failures"].holds is False
    assert "deg" in f["errors_grow_with_distance"].evidence  # the numbers it was decided on


def test_pose_findings_without_day_night_are_undecided():
    d = np.linspace(0.05, 1.0, 500)
    f = _by_id(pose_findings({"mw": {"same": _run("same", d, d)}}, "mw", None, [], 0.1, 20))
    assert f["daynight_failures"].holds is None and "no day/night" in f["daynight_failures"].evidence


def test_vpr_findings_follow_the_data():
    kinds = {"illumination": "illumination", "tilt5-mixed": "tilt", "rearranged-mixed": "rearranged"}
    good = {"illumination": {2: 0.5, 8: 0.9}, "tilt5-mixed": {2: 0.2, 8: 0.3},
            "rearranged-mixed": {2: 0.8, 8: 0.95}}
    raw = {"illumination": {2: 0.3, 8: 0.6}, "tilt5-mixed": {2: 0.1, 8: 0.2},
           "rearranged-mixed": {2: 0.7, 8: 0.9}}
    roles = {"compass_ef": "c-ef", "compass_raw": "c-raw"}
    sim = {"c-ef": {"centers": np.array([0.025, 0.125, 0.425]), "mean": np.array([-0.1, -0.3, -0.4]),
                    "std": np.zeros(3)}}
    f = _by_id(vpr_findings({"c-ef": good, "c-raw": raw}, kinds, sim, roles, []))
    assert f["illumination_harder_than_rearranged"].holds is True
    assert f["finer_grid_harder"].holds is True
    assert f["tilt_is_hard"].holds is True
    assert f["edge_filter_helps_illumination"].holds is True
    assert f["similarity_falls_with_distance"].holds is True
    assert f["compass_tilt_tolerance"].holds is None  # no MinWarping method
    assert "needs a compass and a MinWarping method" in f["compass_tilt_tolerance"].evidence
    # tilt subsets without an upright one: the evidence names what is missing
    only_tilt = {"c-ef": {"tilt5-mixed": {2: 0.2}}}
    f = _by_id(vpr_findings(only_tilt, kinds, sim, roles, []))
    assert f["tilt_is_hard"].holds is None
    assert f["tilt_is_hard"].evidence == "no illumination (upright) subsets to compare"
    f = _by_id(vpr_findings({"c-ef": {"illumination": {2: 0.5}}}, kinds, sim, roles, []))
    assert f["tilt_is_hard"].evidence == "no tilt subsets to compare"
    f = _by_id(vpr_findings({"c-ef": raw, "c-raw": good}, kinds, sim, roles, []))
    assert f["edge_filter_helps_illumination"].holds is False


def test_vpr_findings_ties_at_the_ceiling_are_no_evidence():
    kinds = {"illumination": "illumination", "rearranged-constant": "rearranged"}
    ceiling = {"illumination": {2: 1.0}, "rearranged-constant": {2: 1.0}}
    lower = {"illumination": {2: 0.7}, "rearranged-constant": {2: 0.9}}
    higher = {"illumination": {2: 0.9}, "rearranged-constant": {2: 0.8}}
    auc = {"a": ceiling, "b": ceiling, "c": lower, "d": lower, "e": higher}
    f = _by_id(vpr_findings(auc, kinds, {}, {}, []))
    assert f["illumination_harder_than_rearranged"].holds is True  # 2 of the 3 that differ
    assert "ties are no evidence" in f["illumination_harder_than_rearranged"].evidence
    f = _by_id(vpr_findings({"a": ceiling, "b": ceiling}, kinds, {}, {}, []))
    assert f["illumination_harder_than_rearranged"].holds is None  # nothing tells them apart
    f = _by_id(vpr_findings({"a": ceiling, "e": higher}, kinds, {}, {}, []))
    assert f["illumination_harder_than_rearranged"].holds is False


def test_similarity_by_distance_hand():
    d = np.array([0.0, 0.01, 0.06, 0.07, 0.2])
    s = similarity_by_distance(d, np.array([-1.0, -3.0, -2.0, -2.0, -5.0]), 0.05)
    np.testing.assert_allclose(s["centers"], [0.025, 0.075, 0.225])
    np.testing.assert_allclose(s["mean"], [-2.0, -2.0, -5.0])
    np.testing.assert_allclose(s["std"], [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(s["count"], [2, 2, 1])


def test_reference_numbers_are_the_papers():
    from vpr.evaluation.report import load_reference

    ref = load_reference("fleer-pose")
    mw = ref["errors"]["same"]["minwarping"]
    assert (mw["bearing"]["mean"], mw["bearing"]["median"], mw["bearing"]["p95"]) == (3.02, 1.73, 8.20)
    mw = ref["errors"]["cross"]["minwarping"]
    assert (mw["orientation"]["median"], mw["bearing"]["mean"]) == (1.23, 13.02)
    assert ref["runtime"]["desktop"]["search"] == {"median": 3.1, "p95": 3.3}
    assert load_reference("offermann-vpr")["findings"]
    assert all(f["source"] for f in ref["findings"])
    pytest.importorskip("yaml")


def test_neighbour_similarity_finding_reads_the_04m_bin():
    centers = np.array([0.025, 0.125, 0.375, 0.425])
    kinds = {"illumination": "illumination"}
    auc = {"m-ef": {"illumination": {2: 0.5}}}
    for at_04, expected in ((-0.3, True), (-0.7, False)):
        sim = {"m-ef": {"centers": centers, "mean": np.array([-0.5, -0.6, -0.8, at_04]), "std": np.zeros(4)}}
        f = _by_id(vpr_findings(auc, kinds, sim, {"minwarping_ef": "m-ef"}, []))
        assert f["minwarping_neighbour_similarity"].holds is expected
        assert "0.4 m" in f["minwarping_neighbour_similarity"].evidence
