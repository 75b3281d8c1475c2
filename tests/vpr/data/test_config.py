"""vpr.data.config: typed frozen dataclasses from YAML/dicts, with key paths in every error."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Literal

import pytest

from vpr.data.config import (
    ConfigError,
    as_plain,
    check_fields,
    config_keys,
    from_dict,
    load,
    load_yaml,
    param,
)


@dataclass(frozen=True, kw_only=True)
class Variant:
    config_shorthand: ClassVar[str] = "name"
    name: str = param(pattern=r"[a-z]+", pattern_doc="a lower-case name")
    tilt_deg: float = param(0.0, ge=-15, le=15)


@dataclass(frozen=True, kw_only=True)
class Grid:
    layout: Literal["square", "triangle"] = "square"
    nx: int = param(2, ge=1)
    origin: Literal["center"] | tuple[float, float] = "center"


@dataclass(frozen=True, kw_only=True)
class Setting:
    name: str
    grid: str | Grid = "default"
    variants: tuple[Variant, ...] = param(nonempty=True)
    weights: list[float] = field(default_factory=list)


@dataclass(frozen=True, kw_only=True)
class Spec:
    name: str
    seed: int = param(0, ge=0)
    hdr: bool = False
    scene_seed: int | None = None
    formats: tuple[Literal["a", "b"], ...] = param(("a",), unique=True)
    grids: dict[str, Grid] = field(default_factory=dict)
    settings: tuple[Setting, ...] = ()
    extra: Any = None
    source: str = param("<spec>", internal=True)

    def __post_init__(self) -> None:
        if self.hdr and self.seed == 0:
            raise ValueError("hdr needs a seed")


GOOD = {"name": "x", "grids": {"g": {"nx": 3}},
        "settings": [{"name": "lab", "grid": {"layout": "triangle", "origin": [1, 2]},
                      "variants": ["day", {"name": "night", "tilt_deg": 5}], "weights": [1, 2.5]}]}


def test_builds_nested_frozen_dataclasses() -> None:
    s = from_dict(Spec, GOOD, source="s.yaml")
    assert s.grids == {"g": Grid(nx=3)}
    grid = s.settings[0].grid
    assert isinstance(grid, Grid) and grid.origin == (1.0, 2.0) and isinstance(grid.origin[0], float)
    assert s.settings[0].variants == (Variant(name="day"), Variant(name="night", tilt_deg=5.0))
    assert s.settings[0].weights == [1.0, 2.5] and s.formats == ("a",) and s.source == "<spec>"
    assert from_dict(Spec, as_plain(s)) == s  # round trip through plain data
    assert config_keys(Spec) == ["name", "seed", "hdr", "scene_seed", "formats", "grids", "settings", "extra"]


@pytest.mark.parametrize(("patch", "path", "expect"), [
    ({"colour": 1}, "colour", "unknown key; valid keys: name, seed, hdr, scene_seed, formats"),
    ({"source": "x"}, "source", "unknown key"),
    ({"seed": -1}, "seed", "expected a non-negative integer, got -1"),
    ({"seed": 1.5}, "seed", "expected a non-negative integer, got 1.5"),
    ({"hdr": "yes"}, "hdr", "expected true or false, got 'yes'"),
    ({"formats": ["a", "c"]}, r"formats[1]", "expected one of a, b, got 'c'"),
    ({"formats": ["a", "a"]}, "formats", "expected distinct items, got 'a' twice"),
    ({"grids": {"g": {"nx": 0}}}, "grids.g.nx", "expected a positive integer, got 0"),
    ({"grids": {"g": {"layout": "hex"}}}, "grids.g.layout", "expected one of square, triangle, got 'hex'"),
    ({"settings": [{"name": "lab", "variants": []}]}, "settings[0].variants", "expected a non-empty list"),
    ({"settings": [{"variants": ["day"]}]}, "settings[0].name", "missing required key"),
    ({"settings": [{"name": "l", "variants": ["Day"]}]}, "settings[0].variants[0].name",
     "expected a lower-case name, got 'Day'"),
    ({"settings": [{"name": "l", "variants": [{"name": "d", "tilt_deg": 30}]}]},
     "settings[0].variants[0].tilt_deg", "expected a number in [-15, 15], got 30"),
    ({"settings": [{"name": "l", "variants": [3]}]}, "settings[0].variants[0]",
     "expected a name or a mapping, got 3"),
    ({"settings": [{"name": "l", "grid": {"origin": [1]}, "variants": ["d"]}]}, "settings[0].grid.origin",
     "expected a list of 2 numbers, got [1]"),
    ({"settings": [{"name": "l", "weights": [1, "x"], "variants": ["d"]}]}, "settings[0].weights[1]",
     "expected a number, got 'x'"),
    ({"hdr": True}, "<top>", "hdr needs a seed"),
])
def test_errors_name_file_key_path_and_expectation(patch: dict, path: str, expect: str) -> None:
    with pytest.raises(ConfigError) as info:
        from_dict(Spec, {**GOOD, **patch}, source="s.yaml")
    assert str(info.value).startswith(f"s.yaml: {path}: "), str(info.value)
    assert expect in str(info.value), str(info.value)
    assert isinstance(info.value, ValueError)


def test_not_a_mapping_and_nan() -> None:
    with pytest.raises(ValueError, match=r"^f\.yaml: <top>: expected a mapping, got \[1\]"):
        from_dict(Spec, [1], source="f.yaml")
    with pytest.raises(ValueError, match="tilt_deg: expected a number in"):
        from_dict(Variant, {"name": "d", "tilt_deg": float("nan")})


@dataclass(frozen=True)
class Params:
    radius: float = param(0.15, gt=0)
    span: tuple[float, float] = param((0.5, 2.0), ge=0)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class Outer:
    params: Params = field(default_factory=Params)


def test_check_fields_in_post_init_and_reanchored_paths() -> None:
    assert Params(span=[1, 2]).span == (1.0, 2.0)  # converted in place
    with pytest.raises(ValueError, match=r"^radius: expected a positive number, got 0"):
        Params(radius=0)
    with pytest.raises(ValueError, match=r"^span\[0\]: expected a non-negative number, got -1"):
        Params(span=(-1, 1))

    with pytest.raises(ValueError, match=r"^o\.yaml: params\.radius: expected a positive number"):
        from_dict(Outer, {"params": {"radius": -2}}, source="o.yaml")


def test_yaml_duplicates_malformed_and_missing(tmp_path: Path) -> None:
    p = tmp_path / "d.yaml"
    p.write_text("name: x\nseed: 1\nname: y\n")
    with pytest.raises(ValueError, match=r"d\.yaml: malformed YAML \(line 3\): duplicate key 'name' "
                                         r"\(first on line 1\)"):
        load(Spec, p)
    p.write_text("name: x\nsettings: [unclosed\n")
    with pytest.raises(ValueError, match=r"d\.yaml: malformed YAML \(line \d\)"):
        load_yaml(p)
    with pytest.raises(ValueError, match=r"nope\.yaml: cannot read config file"):
        load_yaml(tmp_path / "nope.yaml")
    p.write_text("name: x\nseed: -3\n")
    with pytest.raises(ValueError, match=re.escape(f"{p}: seed: expected a non-negative integer, got -3")):
        load(Spec, p)


def test_builds_method_params() -> None:
    """Any frozen params dataclass loads (the methods' params: str | PanoramaFormat, Optional tuples)."""
    from vpr.data.formats import get_format
    from vpr.holistic.compass import CompassParams

    p = from_dict(CompassParams, {"n_planes": 5, "elevations": [0.1, 0.2, 0.3]}, source="m.yaml")
    assert p.n_planes == 5 and p.elevations == (0.1, 0.2, 0.3) and p.format == "pano288"
    fmt = get_format("pano384")
    assert from_dict(CompassParams, {"format": fmt}).format is fmt
    with pytest.raises(ValueError, match=r"m\.yaml: params\.n_plane: unknown key; valid keys: n_planes"):
        from_dict(CompassParams, {"n_plane": 5}, source="m.yaml", path="params")
