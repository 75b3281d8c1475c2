"""Fuzz suite of issue 17: property tests over the ``panonav`` argument space and the YAML schemas.

The property everywhere: a clean error (exit code 2 and exactly one ``panonav: error: ...`` line on
stderr, or a ``ValueError``/``TypeError`` naming the file from the library loaders) or a valid
result (exit 0/1, JSON without NaN/Infinity); never a traceback, never another exception, never a
hang (every case runs under a per-case alarm and every test under a pytest timeout).

Runs are seeded (``derandomize=True``, no example database), so CI sees the same cases each time:
over 300 generated cases in all (the ``max_examples`` below). Commands run in-process through
:func:`agents.cli.main` (no subprocess per case). Commands that would start real work (render,
train, benchmarks, homing ...) are parsed only: a number they accept must be finite and in range.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import configs
import scenes
from agents.cli import build_parser, main
from vpr.data.cli_args import parse_args

pytestmark = pytest.mark.timeout(120)

CASE_SECONDS = 20  # a case running longer counts as a hang


def _settings(n: int) -> settings:
    return settings(max_examples=n, derandomize=True, database=None, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


class CaseTimeout(BaseException):
    """Raised by the alarm; a BaseException so that no ``except Exception`` swallows it."""


@contextlib.contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    def _alarm(*_: object) -> None:
        raise CaseTimeout(f"case ran past {seconds} s")

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _no_constant(text: str) -> None:
    raise AssertionError(f"JSON output holds {text}")


def check_clean(code: int, out: str, err: str) -> None:
    """The property of every CLI case."""
    assert "Traceback" not in err and "Traceback" not in out, err[-2000:]
    assert code in (0, 1, 2), f"exit code {code}: {err[-500:]}"
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("panonav: error: "), err
    if code == 0 and out.lstrip()[:1] in ("{", "["):
        json.loads(out, parse_constant=_no_constant)


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with time_limit(CASE_SECONDS), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


PARSER = build_parser()  # main() builds its own once


def parse_only(argv: list[str]) -> tuple[Any, str]:
    err = io.StringIO()
    with time_limit(CASE_SECONDS), contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(err):
        parsed = parse_args(PARSER, argv)
    return parsed, err.getvalue()


# ------------------------------------------------------------------ numbers on the command line
NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(2**70), max_value=2**70).map(str),
    st.sampled_from(["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e308", "-1e308", "1e-400", "0",
                     "-0", "-1", "0x10", "1_000", "", " ", "None", "true", "1,5", "--", "٣"]),
    st.text(max_size=6),
)

# (argv before the option, the option, how many values it takes); the commands would start real
# work, so they are parsed only.
_OUT = "/nonexistent-panonav-fuzz/x.png"
OPTIONS: list[tuple[list[str], str, int]] = [
    *[(["render", "--scene", "computer-lab", "--out", _OUT], o, 1)
      for o in ("--x", "--y", "--yaw", "--tilt-x", "--tilt-y", "--face-size")],
    (["scenes", "gallery", "--out", _OUT], "--variants", 1),
    (["scenes", "bake"], "--workers", 1),
    *[(["bench", "render"], o, 1) for o in ("--seconds", "--face-size")],
    *[(["bench", "minwarping"], o, 1) for o in ("--pairs", "--maps", "--threads", "--seed")],
    *[(["bench", "hybrid"], o, 1) for o in ("--batches", "--threads", "--seed")],
    *[(["bench", "homing"], o, 1) for o in ("--steps", "--seed")],
    *[(["homing", "run"], o, 1) for o in ("--episodes", "--seed", "--max-steps", "--control-period")],
    (["homing", "run"], "--start-radius", 2),
    *[(["homing", "ppo", "--out", "/nonexistent-panonav-fuzz/p"], o, 1)
      for o in ("--timesteps", "--episodes", "--seed", "--n-steps", "--batch-size", "--learning-rate",
                "--max-steps", "--threads")],
    *[(["localization", "run"], o, 1)
      for o in ("--threshold", "--spacing", "--episodes", "--max-steps", "--seed")],
    (["dataset", "generate", "fleer-small", "--out", "/nonexistent-panonav-fuzz/d"], "--workers", 1),
    *[(["hil", "ptu-emulator"], o, 1) for o in ("--port", "--time-scale", "--drop", "--garbage", "--delay",
                                                "--limit", "--disconnect-after", "--seed", "--duration")],
    *[(["capture", "--camera", "folder:x", "--ptu", "none", "--poses", "p.yaml", "--out", "/nonexistent/d"],
       o, 1) for o in ("--exposure-ms", "--exposures", "--ptu-timeout", "--tilts")],
]


def _numbers(ns: Any) -> Iterator[tuple[str, float]]:
    for key, value in vars(ns).items():
        for v in value if isinstance(value, list | tuple) else [value]:
            if isinstance(v, float | int) and not isinstance(v, bool):
                yield key, v


@_settings(170)
@given(case=st.sampled_from(OPTIONS), values=st.lists(NUMBER_TEXT, min_size=2, max_size=2))
def test_fuzz_numeric_options(case, values):
    prefix, option, n = case
    argv = [*prefix, f"{option}={values[0]}"] if n == 1 else [*prefix, option, *values]
    parsed, err = parse_only(argv)
    if isinstance(parsed, int):
        check_clean(parsed, "", err)
        assert parsed == 2
        return
    for key, v in _numbers(parsed):  # accepted: finite and within a sane range
        assert math.isfinite(v) and abs(v) <= 2**31, (option, values, key, v)


# ------------------------------------------------------------------ images given to `panonav home`
@pytest.fixture(scope="module")
def image_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("fuzz-images")
    rng = np.random.default_rng(0)
    scene = cv2.GaussianBlur((rng.random((48, 288)) * 255).astype(np.uint8), (7, 7), 0)
    cv2.imwrite(str(d / "scene.png"), scene)
    cv2.imwrite(str(d / "shifted.png"), np.roll(scene, 17, axis=1))
    return d


IMAGE = st.tuples(
    st.sampled_from([(48, 288), (48, 288, 3), (48, 288, 4), (64, 384, 3), (10, 10), (47, 288), (1, 1)]),
    st.sampled_from(["uint8", "uint16", "float32", "constant"]),
    st.sampled_from([".png", ".tiff", ".jpg", ".yaml"]),
)


def _write_image(d: Path, name: str, spec: tuple) -> str:
    shape, kind, ext = spec
    path = d / f"{name}{ext}"
    if ext == ".yaml":
        path.write_bytes(b"\x89PNG not really")
        return str(path)
    rng = np.random.default_rng(abs(hash(spec)) % 2**32)
    if kind == "constant":
        img = np.full(shape, 7, np.uint8)
    elif kind == "float32":
        img = rng.random(shape, dtype=np.float32)
    else:
        img = (rng.random(shape) * (255 if kind == "uint8" else 65535)).astype(kind)
    if not cv2.imwrite(str(path), img):
        path.write_bytes(b"")
    return str(path)


@_settings(60)
@given(a=st.one_of(st.just(None), IMAGE), b=st.one_of(st.just(None), IMAGE),
       method=st.sampled_from(["minwarping", "compass", "bogus"]),
       preset=st.sampled_from([None, "default", "fast", "nope"]),
       fmt=st.sampled_from(["pano288", "pano384", "weird"]),
       backend=st.sampled_from(["native", "numpy", "gpu"]))
def test_fuzz_home(image_dir, tmp_path_factory, a, b, method, preset, fmt, backend):
    d = tmp_path_factory.mktemp("case")
    first = str(image_dir / "scene.png") if a is None else _write_image(d, "a", a)
    second = str(image_dir / "shifted.png") if b is None else _write_image(d, "b", b)
    argv = ["home", first, second, "--method", method, "--format", fmt, "--backend", backend, "--json"]
    if preset is not None:
        argv += ["--preset", preset]
    code, out, err = run_cli(argv)
    check_clean(code, out, err)
    if code == 0:
        assert set(json.loads(out)) >= {"psi_deg", "distance"}


# ------------------------------------------------------------------ YAML: mutations of real files
SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(10**12), max_value=10**12),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
    st.sampled_from(["sunday", "day", "night", "pano288", "minwarping", "lab", "-1", "1e999"]),
)
VALUES = st.recursive(SCALARS, lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=5), c,
                                                                                  max_size=3),
                      max_leaves=6)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _mutate(doc: Any, data: st.DataObject) -> Any:
    """``doc`` with one key path replaced by a random value, deleted, or given an unknown sibling."""
    doc = copy.deepcopy(doc)
    paths = _paths(doc)
    path = data.draw(st.sampled_from(paths))
    action = data.draw(st.sampled_from(["replace", "delete", "unknown"]))
    if not path:
        return data.draw(VALUES) if action == "replace" else doc
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    if action == "replace":
        parent[path[-1]] = data.draw(VALUES)
    elif action == "delete":
        del parent[path[-1]]
    elif isinstance(parent, dict):
        parent[data.draw(st.text(min_size=1, max_size=6))] = data.draw(SCALARS)
    return doc


def _write_yaml(d: Path, doc: Any, raw_tail: str) -> Path:
    path = d / "fuzz.yaml"
    path.write_text(yaml.safe_dump(doc, allow_unicode=True) + raw_tail, encoding="utf-8")
    return path


RAW_TAILS = st.sampled_from(["", "", "", "\n{{", "\nname: dup\nname: dup\n", "\n\t- x", "\n: :"])


def _loaders() -> dict[str, tuple[Any, Any]]:
    from sim.capture.spec import load_spec as load_dataset_spec
    from sim.envs.config import load_config as load_env_config
    from sim.world.spec import load_spec as load_scene_spec
    from vpr.evaluation.config import load_experiment
    from vpr.learning.runs import load_config as load_training

    def raw(path: Path) -> Any:
        return yaml.safe_load(path.read_text(encoding="utf-8"))

    return {
        "scene": (raw(scenes.spec_path("computer-lab")), load_scene_spec),
        "dataset": (raw(configs.preset_path("datasets", "fleer-small")), load_dataset_spec),
        "env": (raw(configs.preset_path("envs", "homing-default")), load_env_config),
        "experiment": (raw(configs.preset_path("experiments", "fleer-pose")), load_experiment),
        "training": (raw(configs.preset_path("training", "hybrid-vc-small")),
                     lambda p: load_training(p, "hybrid")),
    }


LOADERS = _loaders()


@_settings(60)
@given(kind=st.sampled_from(sorted(LOADERS)), data=st.data(), tail=RAW_TAILS)
def test_fuzz_yaml_schemas(tmp_path_factory, kind, data, tail):
    """Every YAML schema: a mutated shipped file loads, or fails with ValueError/TypeError naming it."""
    base, load = LOADERS[kind]
    path = _write_yaml(tmp_path_factory.mktemp("yaml"), _mutate(base, data), tail)
    try:
        with time_limit(CASE_SECONDS):
            load(path)
    except (ValueError, TypeError) as err:
        assert "Traceback" not in str(err)
        assert "fuzz.yaml" in str(err), f"{kind}: the error does not name the file: {err}"


@_settings(40)
@given(command=st.sampled_from(["evaluate", "train"]), data=st.data(), tail=RAW_TAILS)
def test_fuzz_yaml_through_the_cli(tmp_path_factory, command, data, tail):
    """`evaluate` / `train hybrid` on a mutated config and a folder that holds no dataset: always a
    clean error (about the config, or about the dataset), never a traceback."""
    d = tmp_path_factory.mktemp("cli-yaml")
    kind = "experiment" if command == "evaluate" else "training"
    path = _write_yaml(d, _mutate(LOADERS[kind][0], data), tail)
    (d / "empty").mkdir()
    argv = ([command, str(path)] if command == "evaluate" else ["train", "hybrid", str(path)])
    code, out, err = run_cli([*argv, "--dataset", str(d / "empty"), "--out", str(d / "out"), "--json"])
    check_clean(code, out, err)
    assert code == 2


@_settings(30)
@given(text=st.one_of(st.text(max_size=20), st.binary(max_size=30).map(lambda b: b.decode("latin-1"))),
       command=st.sampled_from([["dataset", "info"], ["dataset", "verify"], ["dataset", "info", "--json"]]))
def test_fuzz_dataset_paths(tmp_path_factory, text, command):
    d = tmp_path_factory.mktemp("paths")
    name = "".join(c for c in text if c not in "/\x00") or "x"
    target = d / name
    if len(name) % 2:
        target.write_bytes(text.encode("utf-8", "replace"))  # a file where a folder is expected
    code, out, err = run_cli([*command[:2], str(target), *command[2:]])
    check_clean(code, out, err)
    assert code == 2
