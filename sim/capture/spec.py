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
    hdr_tonemap: bracket          # log tone map bounds: bracket (the series' recordable range,
                                  # fixed per bracket) | image (each image's own min .. max)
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
``tilt_x_deg``/``tilt_y_deg`` (0), ``random_tilt_deg`` (0: none; else every image of the variant
gets its own random tilt of at most this many degrees, in a random direction, on top of
``tilt_x_deg``/``tilt_y_deg``: rough ground under a robot, paper 001 Section 2.4.3; the drawn tilt
is the image's ``tilt_x``/``tilt_y`` in the index, see :mod:`sim.capture.plan`) and
``description``. ``tilt`` adds, for each variant in ``of``, one variant per axis and angle named
``<base>-tilt<axis>-p<deg>`` / ``-m<deg>`` (same scene variant, illumination and arrangement,
camera tilted about the world x or y axis).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, ClassVar, Literal

import configs
from sim.render.hdr import TONEMAPS
from vpr.data.config import KEBAB, KEBAB_DOC, ConfigError, from_dict, load_yaml, param

__all__ = ["DatasetSpec", "GridSpec", "SettingSpec", "VariantSpec", "preset_names",
           "load_spec", "validate_spec", "spec_from_dict"]

FORMATS = ("pano288", "pano384", "pano384full", "fisheye")
SPLITS = ("training", "validation", "test")
LAYOUTS = ("square", "triangle")
MAX_TILT_DEG = 15.0


def _name(**kw: Any) -> Any:
    return param(pattern=KEBAB, pattern_doc=KEBAB_DOC, **kw)


LIGHTING = ("classic", "baked")
#: keys left out of :meth:`DatasetSpec.to_dict` at these defaults (older specs' metadata unchanged)
_OPTIONAL_DEFAULTS = {"random_yaw": False, "lighting": None, "photometric": None}


@dataclass(frozen=True)
class GridSpec:
    """A regular capture grid. ``square``: node (ix, iy) at ``(ix*d, iy*d)``; ``triangle``
    (equilateral, paper 000): rows along x, row pitch ``d*sqrt(3)/2``, odd rows shifted by ``d/2``.
    ``origin``: world (x, y) of node (0, 0) in metres, or ``"center"`` (grid centred on the
    scene's capture area)."""

    layout: Literal[LAYOUTS]
    spacing: float = param(ge=0.005, le=5.0)
    nx: int = param(ge=1, le=10000)
    ny: int = param(ge=1, le=10000)
    origin: Literal["center"] | tuple[float, float] = "center"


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
    random_tilt_deg: float = 0.0


@dataclass(frozen=True)
class SettingSpec:
    """One setting: a scene captured on one grid under several variants."""

    name: str
    scene: str
    split: Literal[SPLITS]
    grid: GridSpec
    variants: tuple[VariantSpec, ...]
    description: str = ""

    def variant(self, name: str) -> VariantSpec:
        """The variant called ``name`` (KeyError naming the setting if there is none)."""
        for v in self.variants:
            if v.name == name:
                return v
        raise KeyError(f"setting {self.name!r} has no variant {name!r}")

    def metering_variant(self, name: str, per: str = "illumination") -> VariantSpec:
        """The variant whose reference view sets the exposure of variant ``name`` in a metered
        exposure mode. ``per="illumination"`` (``"variant"`` mode): the first upright variant
        with the same illumination and the default arrangement (a camera keeps its exposure when
        objects are moved or it is tilted); ``per="setting"`` (``"setting"`` mode): the first
        upright variant with the default arrangement, for every variant (a fixed camera, as paper
        000's gantry camera). Else ``name`` itself."""
        own = self.variant(name)
        if per not in ("illumination", "setting"):
            raise ValueError(f"per must be 'illumination' or 'setting', got {per!r}")
        for v in self.variants:
            if ((per == "setting" or v.illumination == own.illumination) and v.arrangement == "default"
                    and not v.tilt_x_deg and not v.tilt_y_deg):
                return v
        return own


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
    hdr_tonemap: str = "bracket"
    prefilter: bool = False
    camera: str = "equidistant185"
    face_size: int = 128
    scene_seed: int | None = None
    clearance: float = 0.05
    description: str = ""
    random_yaw: bool = False
    lighting: str | None = None
    photometric: dict[str, Any] | None = None
    source: str = param("<spec>", internal=True)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data (the fully expanded spec, as stored in ``metadata.json``)."""
        d = asdict(self)
        d.pop("source")
        for key, default in _OPTIONAL_DEFAULTS.items():  # left out at their defaults, so the
            if d[key] == default:                          # metadata of older specs is unchanged
                d.pop(key)
        if not self.hdr:
            d.pop("hdr_tonemap")
        for s in d["settings"]:
            for v in s["variants"]:
                if not v["random_tilt_deg"]:
                    v.pop("random_tilt_deg")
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


# ------------------------------------------------------------------ the file schema (before expansion)
def _whole_distinct(headings: tuple[float, ...]) -> None:
    if any(h != round(h) for h in headings) or len(set(headings)) != len(headings):
        raise ValueError(f"expected distinct whole degrees, got {list(headings)}")


def _nonzero(angles: tuple[float, ...]) -> None:
    if 0.0 in angles:
        raise ValueError(f"expected non-zero tilt angles, got {list(angles)}")


@dataclass(frozen=True, kw_only=True)
class _VariantEntry:
    """A variant as written: a scene variant name, or a mapping (defaults resolved on expansion)."""

    config_shorthand: ClassVar[str] = "name"
    name: str = _name()
    scene_variant: str | None = None
    illumination: str | None = _name(default=None)
    arrangement: str = _name(default="default")
    tilt_x_deg: float = param(0.0, ge=-MAX_TILT_DEG, le=MAX_TILT_DEG)
    tilt_y_deg: float = param(0.0, ge=-MAX_TILT_DEG, le=MAX_TILT_DEG)
    random_tilt_deg: float = param(0.0, ge=0.0, le=MAX_TILT_DEG)
    description: str = ""


@dataclass(frozen=True, kw_only=True)
class _TiltEntry:
    of: tuple[str, ...] = param(nonempty=True)
    axes: tuple[Literal["x", "y"], ...] = param(("x", "y"), nonempty=True)
    angles_deg: tuple[float, ...] = param(nonempty=True, ge=-MAX_TILT_DEG, le=MAX_TILT_DEG, check=_nonzero)


@dataclass(frozen=True, kw_only=True)
class _SettingEntry:
    name: str = _name()
    scene: str | None = None
    split: Literal[SPLITS] = "test"
    grid: str | GridSpec
    variants: tuple[_VariantEntry, ...] = param(nonempty=True)
    tilt: _TiltEntry | None = None
    description: str = ""


@dataclass(frozen=True, kw_only=True)
class _DatasetFile:
    name: str = _name()
    description: str = ""
    seed: int = param(0, ge=0, le=2**63 - 1)
    scene_seed: int | None = param(None, ge=0, le=2**31 - 1)
    camera: str = "equidistant185"
    face_size: int = param(128, ge=16, le=1024)
    formats: tuple[Literal[FORMATS], ...] = param(("pano288",), nonempty=True, unique=True)
    hdr: bool = False
    hdr_exposures: int = param(5, ge=2, le=12)
    hdr_tonemap: Literal[TONEMAPS] = "bracket"
    prefilter: bool = False
    random_shift: bool = False
    random_yaw: bool = False
    lighting: Literal[LIGHTING] | None = None
    photometric: str | dict[str, Any] | None = None
    headings_deg: tuple[float, ...] = param((0.0,), nonempty=True, ge=0.0, le=359.999,
                                           check=_whole_distinct)
    clearance: float = param(0.05, ge=0.0, le=1.0)
    grids: dict[str, GridSpec] = param(default_factory=dict)
    settings: tuple[_SettingEntry, ...] = param(nonempty=True)


def _variant(v: _VariantEntry) -> VariantSpec:
    scene_variant = v.scene_variant if v.scene_variant is not None else v.name
    illumination = v.illumination if v.illumination is not None else scene_variant
    return VariantSpec(v.name, scene_variant, illumination, v.arrangement, v.tilt_x_deg, v.tilt_y_deg,
                       v.description, v.random_tilt_deg)


def _tilted(t: _TiltEntry, base: dict[str, VariantSpec], path: str, file: str) -> list[VariantSpec]:
    out = []
    for i, name in enumerate(t.of):
        if name not in base:
            raise ConfigError(file, f"{path}.of[{i}]", f"unknown variant {name!r}; valid: {', '.join(base)}")
        b = base[name]
        if b.tilt_x_deg or b.tilt_y_deg or b.random_tilt_deg:
            raise ConfigError(file, f"{path}.of[{i}]", f"variant {name!r} is already tilted")
        for axis in t.axes:
            for a in t.angles_deg:
                tag = f"{'p' if a > 0 else 'm'}{abs(a):g}"
                out.append(VariantSpec(f"{name}-tilt{axis}-{tag}", b.scene_variant, b.illumination,
                                       b.arrangement, a if axis == "x" else 0.0,
                                       a if axis == "y" else 0.0,
                                       f"{b.name} tilted {a:+g} deg about {axis}"))
    return out


def _setting(s: _SettingEntry, grids: dict[str, GridSpec], path: str, file: str) -> SettingSpec:
    if isinstance(s.grid, str):
        if s.grid not in grids:
            valid = ", ".join(grids) or "(none)"
            raise ConfigError(file, f"{path}.grid", f"unknown grid {s.grid!r}; valid: {valid}")
        grid = grids[s.grid]
    else:
        grid = s.grid
    variants: dict[str, VariantSpec] = {}
    for i, item in enumerate(s.variants):
        v = _variant(item)
        if v.name in variants:
            raise ConfigError(file, f"{path}.variants[{i}].name", f"duplicate variant {v.name!r}")
        variants[v.name] = v
    if s.tilt is not None:
        for v in _tilted(s.tilt, dict(variants), f"{path}.tilt", file):
            if v.name in variants:
                raise ConfigError(file, f"{path}.tilt", f"tilted variant {v.name!r} already exists")
            variants[v.name] = v
    return SettingSpec(s.name, s.scene if s.scene is not None else s.name, s.split, grid,
                       tuple(variants.values()), s.description)


def validate_spec(raw: Any, file: str = "<spec>") -> DatasetSpec:
    """Validate parsed YAML data and return the expanded :class:`DatasetSpec`.

    Raises:
        ValueError: ``"<file>: <key path>: <what was expected>, got <value>"``.
    """
    d = from_dict(_DatasetFile, raw, source=file)
    settings = [_setting(s, d.grids, f"settings[{i}]", file) for i, s in enumerate(d.settings)]
    seen = set()
    for i, s in enumerate(settings):
        if s.name in seen:
            raise ConfigError(file, f"settings[{i}].name", f"duplicate setting {s.name!r}")
        seen.add(s.name)
    return DatasetSpec(
        name=d.name, seed=d.seed, settings=tuple(settings), formats=tuple(d.formats),
        headings_deg=d.headings_deg, random_shift=d.random_shift, hdr=d.hdr,
        hdr_exposures=d.hdr_exposures, hdr_tonemap=d.hdr_tonemap, prefilter=d.prefilter,
        camera=d.camera, face_size=d.face_size,
        scene_seed=d.scene_seed, clearance=d.clearance, description=d.description, source=file,
        **_camera_keys(d, file))


def _camera_keys(d: _DatasetFile, file: str) -> dict[str, Any]:
    """``random_yaw``, ``lighting`` and ``photometric`` of the parsed file (the photometric section
    validated and kept as given, a relative ``crf_file`` made absolute)."""
    from sim.camera.photometric import photometric_from_dict

    if d.random_yaw and d.random_shift:
        raise ConfigError(file, "random_yaw", "random_yaw and random_shift exclude each other; choose one")
    photo = d.photometric
    if photo is not None:
        if isinstance(photo, str):
            photo = {"preset": photo}
        base = Path(file).parent if file not in ("<spec>", "") else None
        photometric_from_dict(photo, source=f"{file}: photometric", base_dir=base)
        photo = dict(photo)
        crf = photo.get("crf_file")
        if isinstance(crf, str) and not Path(crf).is_absolute():  # keep it valid in metadata.json
            photo["crf_file"] = str((base or Path.cwd()) / crf)
    return {"random_yaw": d.random_yaw, "lighting": d.lighting, "photometric": photo}


def preset_names() -> list[str]:
    """Names of the built-in presets (``configs/datasets/*.yaml``)."""
    return configs.preset_names("datasets")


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
        p = configs.preset_path("datasets", str(spec_or_preset))
    return validate_spec(load_yaml(p), str(p))


def spec_from_dict(data: dict[str, Any], source: str = "metadata.json") -> DatasetSpec:
    """Rebuild a :class:`DatasetSpec` from :meth:`DatasetSpec.to_dict` output (metadata.json).
    HDR metadata without ``hdr_tonemap`` was written before the key existed, with ``image``."""
    if data.get("hdr") and "hdr_tonemap" not in data:
        data = {**data, "hdr_tonemap": "image"}
    return replace(from_dict(DatasetSpec, data, source=source), source=source)
