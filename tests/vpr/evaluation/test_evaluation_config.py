"""Experiment configs, the method registry and the pose protocol's sampling (no images rendered)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from vpr.data.formats import get_format
from vpr.evaluation.config import EXPERIMENT_DIR, experiment_names, load_experiment, parse_experiment
from vpr.evaluation.methods import build_method, build_retrieval, method_kinds
from vpr.evaluation.runner import evaluate


def _raw(name: str) -> dict:
    return yaml.safe_load((EXPERIMENT_DIR / f"{name}.yaml").read_text())


def test_builtin_experiments_load():
    assert {"fleer-pose", "offermann-vpr"} <= set(experiment_names())
    pose, vpr = load_experiment("fleer-pose"), load_experiment("offermann-vpr")
    assert pose.protocol == "pose" and "minwarping" in [m.name for m in pose.methods]
    assert vpr.protocol == "vpr" and vpr.vpr.subsampling == (2, 4, 8) and vpr.vpr.n_thresholds == 100


def test_unknown_experiment_lists_builtins(tmp_path):
    with pytest.raises(ValueError, match="built-in experiments: fleer-pose, .*offermann-vpr"):
        load_experiment("fleer-psoe")
    with pytest.raises(ValueError, match=r"unknown experiment 'nope'; built-in experiments: .*fleer-pose"):
        evaluate("nope", tmp_path, tmp_path / "out")


def test_unknown_keys_list_valid_ones():
    raw = _raw("fleer-pose")
    raw["pose"]["same_pair"] = 3
    with pytest.raises(ValueError, match=r"pose\.same_pair: unknown key; valid keys: same_pairs"):
        parse_experiment(raw)
    raw = _raw("offermann-vpr")
    raw["colour"] = True
    with pytest.raises(ValueError, match="colour: unknown key; valid keys: name, protocol"):
        parse_experiment(raw)
    raw = _raw("offermann-vpr")
    raw["methods"][0]["param"] = {}
    with pytest.raises(ValueError, match=r"methods\[0\]\.param: unknown key; valid keys: name, method"):
        parse_experiment(raw)


@pytest.mark.parametrize(("path", "value", "message"), [
    (("pose", "same_pairs"), 0, "positive integer"),
    (("pose", "bin_width"), "10cm", "positive number"),
    (("protocol",), "homing", "expected one of pose, vpr"),
    (("methods",), [], "non-empty list"),
])
def test_bad_values_say_what_was_expected(path, value, message):
    raw = _raw("fleer-pose")
    target = raw
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    with pytest.raises(ValueError, match=message):
        parse_experiment(raw, source="x.yaml")


def test_duplicate_method_names_rejected():
    raw = _raw("fleer-pose")
    raw["methods"].append(dict(raw["methods"][0]))
    with pytest.raises(ValueError, match="unique"):
        parse_experiment(raw)


def test_registry_rejects_unknown_kinds_and_params():
    cfg = parse_experiment(_raw("fleer-pose"))
    fmt = get_format("pano288")
    assert {"compass", "minwarping"} <= set(method_kinds())
    bad = cfg.methods[0].__class__("x", "sift-ransac", {})
    with pytest.raises(ValueError, match="unknown method kind 'sift-ransac'; registered kinds: .*compass"):
        build_method(bad, fmt)
    bad = cfg.methods[0].__class__("x", "minwarping", {"n_alfa": 96})
    with pytest.raises(ValueError, match="valid parameters"):
        build_method(bad, fmt)
    bad = cfg.methods[0].__class__("x", "minwarping", {"preset": "nope"})
    with pytest.raises(ValueError, match="unknown MinWarping preset"):
        build_method(bad, fmt)
    bad = cfg.methods[0].__class__("r", "netvlad", {})
    with pytest.raises(ValueError, match="unknown retrieval kind 'netvlad'; registered kinds: "):
        build_retrieval(bad, fmt)
    bad = cfg.methods[0].__class__("x", "vpr.nothing_here:factory", {})
    with pytest.raises(ValueError, match="cannot load factory 'vpr.nothing_here:factory'"):
        build_method(bad, fmt)


def test_methods_take_the_dataset_format():
    m = build_method(load_experiment("offermann-vpr").methods[0], get_format("pano384"))
    assert m.impl.geometry.fmt.name == "pano384"
    img = np.zeros((64, 384, 3), np.uint8)
    img[20:40, ::7] = 200
    d = m.distances(img, np.stack([img, np.roll(img, 5, axis=1)]))
    assert d.shape == (2,) and np.all((d >= 0) & (d <= 1))


@pytest.mark.parametrize("kind", ["minwarping", "compass"])
def test_downsample_runs_the_method_on_pooled_panoramas(kind):
    from vpr.evaluation.config import MethodConfig
    from vpr.holistic.preprocessing import average_pool

    fmt = get_format("pano384")
    params = {"n_alpha": 48, "n_psi": 48} if kind == "minwarping" else {}
    pooled = build_method(MethodConfig("p", kind, {"downsample": 2, **params}), fmt)
    direct = build_method(MethodConfig("d", kind, {"format": fmt.pooled(2), **params}), fmt)
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (64, 384, 3), dtype=np.uint8)
    maps = np.stack([img, np.roll(img, 24, axis=1), img[::-1].copy()])
    small = average_pool(maps, 2)
    np.testing.assert_array_equal(pooled.distances(img, maps), direct.distances(small[0], small))
    got, ref = pooled.estimate(img, maps[1], timed=True), direct.estimate(small[0], small[1])
    assert (got.psi, got.distance) == (ref.psi, ref.distance)
    assert np.isclose(got.psi, -2 * np.pi * 24 / 384)  # the raw roll of 24 columns (22.5 deg)
    assert "preprocessing" in got.stage_ms and pooled.gives_bearing == direct.gives_bearing
    with pytest.raises(ValueError, match=r"argument 'query': got shape \(32, 192, 3\)"):
        pooled.distances(small[0], maps)


def test_downsample_is_validated():
    from vpr.evaluation.config import MethodConfig

    fmt = get_format("pano384")
    for params, message in (({"downsample": 0}, "'downsample' must be a positive integer, got 0"),
                            ({"downsample": "2"}, "'downsample' must be a positive integer"),
                            ({"downsample": 5}, "pooling factor 5 must be a positive integer dividing"),
                            ({"downsample": 2, "format": "pano384"}, r"drop \['format'\]"),
                            ({"downsample": 8}, "'n_alpha'|n_alpha")):
        with pytest.raises(ValueError, match=message):
            build_method(MethodConfig("m", "minwarping", params), fmt)
