"""Dataset spec schema and validation: YAML file or preset name -> checked :class:`DatasetSpec`.

A dataset spec (``configs/datasets/*.yaml``) says what to capture: the settings (scenes) with
their split, grid and appearance variants, the headings, the image formats, HDR on or off, the
random forward-direction shift of paper 000 and the seed. Lengths are metres, angles degrees.
Every problem raises ``ValueError`` naming the file, the key path (``settings[2].variants[0].name``)
and what was expected; unknown keys list the valid ones.

Top-level keys (defaults in parentheses)::

    name: fleer                   # required, kebab-case
    description: ""
    seed: 0                       # drives the per-job random shift; scenes use scene_seed
    scene_seed: null              # passed to build_scene (null = the scene file's own seed)
    camera: equidistant185        # configs/cameras/<name>.yaml or a path (fisheye format)
    face_size: 128                # cube face edge in pixels
    formats: [pano288]            # pano288 | pano384 | pano384full | fisheye
    hdr: false                    # exposure series + Robertson fusion, 16-bit PNG
    prefilter: false              # 7x7 box average while unfolding (paper 001 Table B.19)
    hdr_exposures: 5
    random_shift: false           # paper 000: random integer column shift (yaw) per image
    random_yaw: false             # continuous random yaw per image (uniform in [0, 360) deg)
    lighting: null                # classic | baked (null = the scene's default)
    photometric: null             # camera model: a preset name or {preset: P, <field>: value}
                                  # (sim.camera.photometric); null = none with classic lighting
    headings_deg: [0]             # nominal robot headings per node (paper 001: 0, 90, 180, 270)
    clearance: 0.05               # free radius (m) every grid node must have in its scene
    grids: {NAME: {layout: square|triangle, spacing: M, nx: N, ny: N, origin: center|[x, y]}}
    settings:
      - name: gantry-lab          # dataset name of the setting (kebab-case)
        scene: gantry-lab         # scene name or YAML path for build_scene (default: name)
        split: test               # training | validation | test
        grid: triangle5           # a name from grids, or an inline grid mapping
        variants:                 # each: a scene variant name, or a mapping
          - lights-on
          - {name: open-cabinets, scene_variant: cabinets-open, illumination: lights-on,
             arrangement: cabinets-open}
        tilt: {of: [lights-on, lights-off], axes: [x, y], angles_deg: [-10, -5, 5, 10]}

A variant mapping has ``name``, ``scene_variant`` (default: name), ``illumination`` (label used
for appearance subsets; default: scene_variant), ``arrangement`` (default ``"default"``),
``tilt_x_deg``/``tilt_y_deg`` (0) and ``description``. ``tilt`` adds, for each variant in ``of``,
one variant per axis and angle named ``<base>-tilt<axis>-p<deg>`` / ``-m<deg>`` (same scene
variant, illumination and arrangement, camera tilted about the world x or y axis).
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml

__all__ = ["DatasetSpec", "GridSpec", "SettingSpec", "VariantSpec", "PRESET_DIR", "preset_names",
           "load_spec", "validate_spec", "spec_from_dict"]

PRESET_DIR = Path(__file__).resolve().parents[2] / "configs" / "datasets"
FORMATS = ("pano288", "pano384", "pano384full", "fisheye")
SPLITS = ("training", "validation", "test")
LAYOUTS = ("square", "triangle")
MAX_TILT_DEG = 15.0
_NAME = re.compile(r"[a-z0-9]+([.+-][a-z0-9]+)*")

_TOP = ("name", "description", "seed", "scene_seed", "camera", "face_size", "formats", "hdr",
        "hdr_exposures", "prefilter", "random_shift", "headings_deg", "clearance", "grids", "settings",
        "random_yaw", "lighting", "photometric")
LIGHTING = ("classic", "baked")
_OPTIONAL_DEFAULTS = {"random_yaw": False, "lighting": None, "photometric": None}
_GRID = ("layout", "spacing", "nx", "ny", "origin")
_SETTING = ("name", "scene", "split", "grid", "variants", "tilt", "description")
_VARIANT = ("name", "scene_variant", "illumination", "arrangement", "tilt_x_deg", "tilt_y_deg",
            "description")
_TILT = ("of", "axes", "angles_deg")


@dataclass(frozen=True)
class GridSpec:
    """A regular capture grid. ``square``: node (ix, iy) at ``(ix*d, iy*d)``; ``triangle``
    (equilateral, paper 000): rows along x, row pitch ``d*sqrt(3)/2``, odd rows shifted by ``d/2``.
    ``origin``: world (x, y) of node (0, 0) in metres, or ``"center"`` (grid centred on the
    scene's capture area)."""

    layout: str
    spacing: float
    nx: int
    ny: int
    origin: str | tuple[float, float] = "center"


@dataclass(frozen=True)
class VariantSpec:
    """One appearance variant of a setting (angles in degrees)."""

    name: str
    scene_variant: str
    illumination: str
    arrangement: str = "default"
    tilt_x_deg: float = 0.0
    tilt_y_deg: float = 0.0
    description: str = ""


@dataclass(frozen=True)
class SettingSpec:
    """One setting: a scene captured on one grid under several variants."""

    name: str
    scene: str
    split: str
    grid: GridSpec
    variants: tuple[VariantSpec, ...]
    description: str = ""


@dataclass(frozen=True)
class DatasetSpec:
    """A validated dataset spec; ``source`` is the file it came from (for messages)."""

    name: str
    seed: int
    settings: tuple[SettingSpec, ...]
    formats: tuple[str, ...] = ("pano288",)
    headings_deg: tuple[float, ...] = (0.0,)
    random_shift: bool = False
    hdr: bool = False
    hdr_exposures: int = 5
    prefilter: bool = False
    camera: str = "equidistant185"
    face_size: int = 128
    scene_seed: int | None = None
    clearance: float = 0.05
    description: str = ""
    random_yaw: bool = False
    lighting: str | None = None
    photometric: dict[str, Any] | None = None
    source: str = "<spec>"

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data (the fully expanded spec, as stored in ``metadata.json``)."""
        d = asdict(self)
        d.pop("source")
        for key, default in _OPTIONAL_DEFAULTS.items():  # left out at their defaults, so the
            if d[key] == default:                          # metadata of older specs is unchanged
                d.pop(key)
        return d

    def photometric_params(self) -> Any:
        """The :class:`~sim.camera.photometric.PhotometricParams` of the ``photometric`` section,
        or None when the spec has none."""
        if self.photometric is None:
            return None
        from sim.camera.photometric import photometric_from_dict

        return photometric_from_dict(self.photometric, source=f"{self.source}: photometric")

    def setting(self, name: str) -> SettingSpec:
        """The setting called ``name``; ``ValueError`` lists the valid names."""
        for s in self.settings:
            if s.name == name:
                return s
        raise ValueError(f"{self.source}: unknown setting {name!r}; "
                         f"valid: {', '.join(s.name for s in self.settings)}")


class _Ctx:
    """Error context: the file name, so every message starts with it."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, path: str, msg: str) -> ValueError:
        return ValueError(f"{self.file}: {path or '<top>'}: {msg}")

    def mapping(self, value: Any, keys: tuple[str, ...], path: str,
                required: tuple[str, ...] = ()) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(path, f"expected a mapping, got {value!r}")
        for key in value:
            if key not in keys:
                where = f"{path}.{key}" if path else str(key)
                raise self.fail(where, f"unknown key; valid keys: {', '.join(keys)}")
        for key in required:
            if value.get(key) is None:
                raise self.fail(f"{path}.{key}" if path else key, "missing required key")
        return value

    def number(self, value: Any, path: str, lo: float | None = None, hi: float | None = None,
               integer: bool = False) -> Any:
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not ok or (integer and not isinstance(value, int)):
            raise self.fail(path, f"expected {'an integer' if integer else 'a number'}, got {value!r}")
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise self.fail(path, f"expected a value in [{lo}, {hi}], got {value!r}")
        return int(value) if integer else float(value)

    def name(self, value: Any, path: str) -> str:
        if not isinstance(value, str) or not _NAME.fullmatch(value):
            raise self.fail(path, f"expected a lower-case name of [a-z0-9] parts joined by '-', "
                                  f"'+' or '.', got {value!r}")
        return value

    def string(self, value: Any, path: str) -> str:
        if not isinstance(value, str):
            raise self.fail(path, f"expected a string, got {value!r}")
        return value

    def boolean(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(path, f"expected true or false, got {value!r}")
        return value

    def seq(self, value: Any, path: str, nonempty: bool = True) -> list[Any]:
        if not isinstance(value, list) or (nonempty and not value):
            raise self.fail(path, f"expected a {'non-empty ' if nonempty else ''}list, got {value!r}")
        return value


def _grid(raw: Any, path: str, c: _Ctx) -> GridSpec:
    g = c.mapping(raw, _GRID, path, required=("layout", "spacing", "nx", "ny"))
    if g["layout"] not in LAYOUTS:
        raise c.fail(f"{path}.layout", f"expected one of {', '.join(LAYOUTS)}, got {g['layout']!r}")
    origin: Any = g.get("origin", "center")
    if origin != "center":
        if not (isinstance(origin, list) and len(origin) == 2):
            raise c.fail(f"{path}.origin", f"expected 'center' or [x, y] in metres, got {origin!r}")
        origin = tuple(c.number(v, f"{path}.origin[{i}]") for i, v in enumerate(origin))
    return GridSpec(g["layout"], c.number(g["spacing"], f"{path}.spacing", 0.005, 5.0),
                    c.number(g["nx"], f"{path}.nx", 1, 10000, integer=True),
                    c.number(g["ny"], f"{path}.ny", 1, 10000, integer=True), origin)


def _variant(raw: Any, path: str, c: _Ctx) -> VariantSpec:
    if isinstance(raw, str):
        raw = {"name": raw}
    v = c.mapping(raw, _VARIANT, path, required=("name",))
    name = c.name(v["name"], f"{path}.name")
    scene_variant = c.string(v.get("scene_variant", name), f"{path}.scene_variant")
    tilt = [c.number(v.get(k, 0.0), f"{path}.{k}", -MAX_TILT_DEG, MAX_TILT_DEG)
            for k in ("tilt_x_deg", "tilt_y_deg")]
    return VariantSpec(name, scene_variant,
                       c.name(v.get("illumination", scene_variant), f"{path}.illumination"),
                       c.name(v.get("arrangement", "default"), f"{path}.arrangement"),
                       tilt[0], tilt[1], c.string(v.get("description", ""), f"{path}.description"))


def _tilted(raw: Any, base: dict[str, VariantSpec], path: str, c: _Ctx) -> list[VariantSpec]:
    t = c.mapping(raw, _TILT, path, required=("of", "angles_deg"))
    out = []
    for i, name in enumerate(c.seq(t["of"], f"{path}.of")):
        if name not in base:
            raise c.fail(f"{path}.of[{i}]", f"unknown variant {name!r}; valid: {', '.join(base)}")
        b = base[name]
        if b.tilt_x_deg or b.tilt_y_deg:
            raise c.fail(f"{path}.of[{i}]", f"variant {name!r} is already tilted")
        for j, axis in enumerate(c.seq(t.get("axes", ["x", "y"]), f"{path}.axes")):
            if axis not in ("x", "y"):
                raise c.fail(f"{path}.axes[{j}]", f"expected 'x' or 'y', got {axis!r}")
            for k, a in enumerate(c.seq(t["angles_deg"], f"{path}.angles_deg")):
                a = c.number(a, f"{path}.angles_deg[{k}]", -MAX_TILT_DEG, MAX_TILT_DEG)
                if a == 0:
                    raise c.fail(f"{path}.angles_deg[{k}]", "expected a non-zero tilt angle")
                tag = f"{'p' if a > 0 else 'm'}{abs(a):g}"
                out.append(VariantSpec(f"{name}-tilt{axis}-{tag}", b.scene_variant, b.illumination,
                                       b.arrangement, a if axis == "x" else 0.0,
                                       a if axis == "y" else 0.0,
                                       f"{b.name} tilted {a:+g} deg about {axis}"))
    return out


def _setting(raw: Any, grids: dict[str, GridSpec], path: str, c: _Ctx) -> SettingSpec:
    s = c.mapping(raw, _SETTING, path, required=("name", "grid", "variants"))
    name = c.name(s["name"], f"{path}.name")
    split = s.get("split", "test")
    if split not in SPLITS:
        raise c.fail(f"{path}.split", f"expected one of {', '.join(SPLITS)}, got {split!r}")
    g = s["grid"]
    if isinstance(g, str):
        if g not in grids:
            raise c.fail(f"{path}.grid", f"unknown grid {g!r}; valid: {', '.join(grids) or '(none)'}")
        grid = grids[g]
    else:
        grid = _grid(g, f"{path}.grid", c)
    variants: dict[str, VariantSpec] = {}
    for i, item in enumerate(c.seq(s["variants"], f"{path}.variants")):
        v = _variant(item, f"{path}.variants[{i}]", c)
        if v.name in variants:
            raise c.fail(f"{path}.variants[{i}].name", f"duplicate variant {v.name!r}")
        variants[v.name] = v
    if s.get("tilt") is not None:
        for v in _tilted(s["tilt"], dict(variants), f"{path}.tilt", c):
            if v.name in variants:
                raise c.fail(f"{path}.tilt", f"tilted variant {v.name!r} already exists")
            variants[v.name] = v
    return SettingSpec(name, c.string(s.get("scene", name), f"{path}.scene"), split, grid,
                       tuple(variants.values()), c.string(s.get("description", ""),
                                                          f"{path}.description"))


def validate_spec(raw: Any, file: str = "<spec>") -> DatasetSpec:
    """Validate parsed YAML data and return the expanded :class:`DatasetSpec`.

    Raises:
        ValueError: ``"<file>: <key path>: <what was expected>, got <value>"``.
    """
    c = _Ctx(file)
    d = c.mapping(raw, _TOP, "", required=("name", "settings"))
    grids = {}
    if d.get("grids") is not None:
        if not isinstance(d["grids"], dict):
            raise c.fail("grids", f"expected a mapping of grid names, got {d['grids']!r}")
        grids = {str(k): _grid(v, f"grids.{k}", c) for k, v in d["grids"].items()}
    settings = [_setting(s, grids, f"settings[{i}]", c)
                for i, s in enumerate(c.seq(d["settings"], "settings"))]
    seen = set()
    for i, s in enumerate(settings):
        if s.name in seen:
            raise c.fail(f"settings[{i}].name", f"duplicate setting {s.name!r}")
        seen.add(s.name)
    formats = c.seq(d.get("formats", ["pano288"]), "formats")
    for i, f in enumerate(formats):
        if f not in FORMATS:
            raise c.fail(f"formats[{i}]", f"expected one of {', '.join(FORMATS)}, got {f!r}")
    if len(set(formats)) != len(formats):
        raise c.fail("formats", f"duplicate format in {formats}")
    headings = [c.number(h, f"headings_deg[{i}]", 0.0, 359.999)
                for i, h in enumerate(c.seq(d.get("headings_deg", [0]), "headings_deg"))]
    if any(h != round(h) for h in headings) or len(set(headings)) != len(headings):
        raise c.fail("headings_deg", f"expected distinct whole degrees, got {headings}")
    scene_seed = d.get("scene_seed")
    extra = _camera_keys(d, c)
    return DatasetSpec(**extra,
        name=c.name(d["name"], "name"),
        seed=c.number(d.get("seed", 0), "seed", 0, 2**63 - 1, integer=True),
        settings=tuple(settings), formats=tuple(formats),
        headings_deg=tuple(float(h) for h in headings),
        random_shift=c.boolean(d.get("random_shift", False), "random_shift"),
        hdr=c.boolean(d.get("hdr", False), "hdr"),
        hdr_exposures=c.number(d.get("hdr_exposures", 5), "hdr_exposures", 2, 12, integer=True),
        prefilter=c.boolean(d.get("prefilter", False), "prefilter"),
        camera=c.string(d.get("camera", "equidistant185"), "camera"),
        face_size=c.number(d.get("face_size", 128), "face_size", 16, 1024, integer=True),
        scene_seed=None if scene_seed is None else c.number(scene_seed, "scene_seed", 0,
                                                            2**31 - 1, integer=True),
        clearance=c.number(d.get("clearance", 0.05), "clearance", 0.0, 1.0),
        description=c.string(d.get("description", ""), "description"), source=file)


def _camera_keys(d: dict[str, Any], c: _Ctx) -> dict[str, Any]:
    """``random_yaw``, ``lighting`` and ``photometric`` (validated; the section kept as given)."""
    from sim.camera.photometric import photometric_from_dict

    random_yaw = c.boolean(d.get("random_yaw", False), "random_yaw")
    if random_yaw and d.get("random_shift", False):
        raise c.fail("random_yaw", "random_yaw and random_shift exclude each other; choose one")
    lighting = d.get("lighting")
    if lighting is not None and lighting not in LIGHTING:
        raise c.fail("lighting", f"expected one of {', '.join(LIGHTING)} or null, got {lighting!r}")
    photo = d.get("photometric")
    if photo is not None:
        if isinstance(photo, str):
            photo = {"preset": photo}
        base = Path(c.file).parent if c.file not in ("<spec>", "") else None
        photometric_from_dict(photo, source=f"{c.file}: photometric", base_dir=base)
        photo = dict(photo)
        crf = photo.get("crf_file")
        if isinstance(crf, str) and not Path(crf).is_absolute():  # keep it valid in metadata.json
            photo["crf_file"] = str((base or Path.cwd()) / crf)
    return {"random_yaw": random_yaw, "lighting": lighting, "photometric": photo}


def preset_names() -> list[str]:
    """Names of the built-in presets (``configs/datasets/*.yaml``)."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.yaml"))


def load_spec(spec_or_preset: str | Path) -> DatasetSpec:
    """Load a spec from a YAML path or a preset name (``offermann``, ``fleer-small``, ...).

    Raises:
        ValueError: unknown preset (listing the valid ones), unreadable file, malformed YAML or
            invalid content (naming the file and key path).
    """
    p = Path(spec_or_preset)
    if p.suffix not in (".yaml", ".yml"):
        if str(spec_or_preset) not in preset_names():
            raise ValueError(f"unknown dataset preset {str(spec_or_preset)!r}; expected a YAML "
                             f"path or one of {', '.join(preset_names())}")
        p = PRESET_DIR / f"{spec_or_preset}.yaml"
    try:
        raw = yaml.safe_load(p.read_text(encoding="utf-8"))
    except OSError as err:
        raise ValueError(f"{p}: cannot read dataset spec: {err.strerror or err}") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = f" (line {mark.line + 1})" if mark is not None else ""
        raise ValueError(f"{p}: malformed YAML{line}: {getattr(err, 'problem', err)}") from None
    return validate_spec(raw, str(p))


def spec_from_dict(data: dict[str, Any], source: str = "metadata.json") -> DatasetSpec:
    """Rebuild a :class:`DatasetSpec` from :meth:`DatasetSpec.to_dict` output (metadata.json)."""
    settings = []
    for s in data["settings"]:
        g = dict(s["grid"])
        if isinstance(g["origin"], list):
            g["origin"] = tuple(g["origin"])
        settings.append(SettingSpec(s["name"], s["scene"], s["split"], GridSpec(**g),
                                    tuple(VariantSpec(**v) for v in s["variants"]),
                                    s.get("description", "")))
    rest = {k: v for k, v in data.items() if k != "settings"}
    rest["formats"] = tuple(rest["formats"])
    rest["headings_deg"] = tuple(rest["headings_deg"])
    return DatasetSpec(settings=tuple(settings), source=source, **rest)
