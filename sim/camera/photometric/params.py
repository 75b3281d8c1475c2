"""Parameters of the photometric camera model: one frozen dataclass, named presets, validation.

Units. Radiance comes in arbitrary positive linear units. The sensor's *exposure* ``t`` and
analog *gain* ``g`` are relative: a pixel of radiance ``L`` behind vignetting ``V`` collects
``L * V * t`` of the full well at gain 1, and reads ``L * V * t * g`` of full scale (clipped at
1). So ``L * t * g = 1`` saturates the sensor; ``exposure_min`` / ``exposure_max`` are in the
same units as ``t``.

Presets live in ``configs/photometric/<name>.yaml`` (a mapping of field names to values, plus
``description``); :func:`photometric_from_dict` builds a parameter set from such a mapping, or
from a ``photometric:`` section of a dataset spec / environment config, starting from a
``preset`` and overriding the listed fields. Unknown keys and bad values raise ``ValueError``
naming the key and what was expected.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from vpr.data.config import load_yaml

__all__ = ["PhotometricParams", "EXPOSURE_MODES", "METERED_MODES", "RESPONSES", "VIGNETTING", "PRESET_DIR",
           "DEFAULT_PRESET", "photometric_preset_names", "photometric_preset",
           "photometric_from_dict"]

PRESET_DIR = Path(__file__).resolve().parents[3] / "configs" / "photometric"
DEFAULT_PRESET = "fleer"
EXPOSURE_MODES = ("auto", "variant", "setting", "fixed")
#: the modes that meter once on a reference view and then keep the exposure
METERED_MODES = ("variant", "setting")
RESPONSES = ("srgb", "gamma", "linear", "crf")
VIGNETTING = ("none", "cos4", "poly")


@dataclass(frozen=True)
class PhotometricParams:
    """A camera's photometric behaviour (defaults: preset ``fleer``, paper 001's robot camera).

    Attributes:
        exposure_mode: ``"auto"`` (per frame: the exposure that brings the metered mean output
            to ``target_mean``, within the exposure and gain limits, as a camera's controller
            settles to), ``"variant"`` (metered once per lighting variant on a reference view,
            then fixed), ``"setting"`` (metered once per setting, on its first variant, then
            fixed for every variant: a fixed camera, as paper 000's gantry camera with its
            fixed gain and exposure times) or ``"fixed"`` (``exposure`` at gain 1).
        exposure: relative exposure time of ``"fixed"`` mode (see the module docstring).
        target_mean: mean output level in (0, 1) that auto exposure aims for (after the response
            curve, over the metered pixels).
        meter_exclude_zenith_deg: pixels closer than this to the optical axis are not metered
            (paper 001 footnote 3 leaves out the topmost 15 deg, where ceiling lights sit).
        exposure_min, exposure_max: limits of the exposure time (relative units, > 0).
        gain_max: largest analog gain (>= 1); auto exposure raises the gain only once the
            exposure time is at ``exposure_max``.
        response: ``"srgb"``, ``"gamma"`` (``v ** (1 / gamma)``), ``"linear"`` or ``"crf"`` (a
            measured inverse response table loaded from ``crf_file``).
        gamma: exponent of the ``"gamma"`` response (> 0).
        crf_file: path of a 256-entry inverse response (``.npy`` or text, ``[256]``,
            ``[256, 3]`` or OpenCV's ``[256, 1, 3]``, as ``cv2.createCalibrateDebevec/Robertson``
            return it); relative paths are resolved by the caller's ``base_dir``.
        full_well: electrons at full scale and gain 1 per sensor pixel (shot noise: Poisson in
            electrons); 0 = no shot noise.
        read_noise: read noise per sensor pixel in electrons rms (Gaussian, before the gain);
            0 = none. (An output pixel averaging several sensor pixels: ``sensor.expose``.)
        vignetting: ``"none"``, ``"cos4"`` (``cos(vignetting_scale * theta) ** 4``) or
            ``"poly"`` (``1 + a1 theta^2 + a2 theta^4 + ...`` with ``vignetting_coeffs``), theta =
            the ray's angle off the optical axis in radians.
        vignetting_scale: angle scale of ``"cos4"`` in (0, 1] (1 = the pinhole law; a fisheye
            lens falls off much less: 0.5 gives 0.25 at 90 deg).
        vignetting_coeffs: the even polynomial's coefficients ``a1, a2, ...`` of ``"poly"``.
        bits: output bit depth, 8 (uint8) or 12 (uint16 in [0, 4095]).
        description: free text.
    """

    exposure_mode: str = "auto"
    exposure: float = 1.0
    target_mean: float = 0.45
    meter_exclude_zenith_deg: float = 15.0
    exposure_min: float = 1e-6
    exposure_max: float = 1e6
    gain_max: float = 4.0
    response: str = "srgb"
    gamma: float = 2.2
    crf_file: str | None = None
    full_well: float = 8000.0
    read_noise: float = 6.0
    vignetting: str = "poly"
    vignetting_scale: float = 0.5
    vignetting_coeffs: tuple[float, ...] = (-0.12,)
    bits: int = 8
    description: str = ""

    def __post_init__(self) -> None:
        _choice("exposure_mode", self.exposure_mode, EXPOSURE_MODES)
        _choice("response", self.response, RESPONSES)
        _choice("vignetting", self.vignetting, VIGNETTING)
        _number("exposure", self.exposure, lo=0.0, open_lo=True)
        _number("target_mean", self.target_mean, lo=0.0, hi=1.0, open_lo=True, open_hi=True)
        _number("meter_exclude_zenith_deg", self.meter_exclude_zenith_deg, lo=0.0, hi=89.0)
        _number("exposure_min", self.exposure_min, lo=0.0, open_lo=True)
        _number("exposure_max", self.exposure_max, lo=self.exposure_min)
        _number("gain_max", self.gain_max, lo=1.0, hi=1e4)
        _number("gamma", self.gamma, lo=0.05, hi=10.0)
        _number("full_well", self.full_well, lo=0.0)
        if 0 < self.full_well < 10:
            raise ValueError(f"full_well must be 0 (no shot noise) or >= 10 electrons, "
                             f"got {self.full_well!r}")
        _number("read_noise", self.read_noise, lo=0.0, hi=1e4)
        _number("vignetting_scale", self.vignetting_scale, lo=0.0, hi=1.0, open_lo=True)
        coeffs = self.vignetting_coeffs
        if not isinstance(coeffs, tuple | list) or len(coeffs) > 6:
            raise ValueError(f"vignetting_coeffs must be a list of at most 6 numbers, got {coeffs!r}")
        for i, c in enumerate(coeffs):
            _number(f"vignetting_coeffs[{i}]", c, lo=-10.0, hi=10.0)
        object.__setattr__(self, "vignetting_coeffs", tuple(float(c) for c in coeffs))
        if isinstance(self.bits, bool) or self.bits not in (8, 12):
            raise ValueError(f"bits must be 8 or 12, got {self.bits!r}")
        if self.response == "crf" and not self.crf_file:
            raise ValueError("crf_file must name a response table when response is 'crf'")
        if self.crf_file is not None and not isinstance(self.crf_file, str):
            raise ValueError(f"crf_file must be a path string or null, got {self.crf_file!r}")
        if not isinstance(self.description, str):
            raise ValueError(f"description must be a string, got {self.description!r}")

    @property
    def max_level(self) -> int:
        """Largest output code: 255 (8 bit) or 4095 (12 bit)."""
        return (1 << self.bits) - 1

    @property
    def dtype(self) -> type:
        """Output dtype: ``np.uint8`` for 8 bit, ``np.uint16`` for 12 bit."""
        import numpy as np

        return np.uint8 if self.bits == 8 else np.uint16

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able mapping of every field (as stored in dataset metadata)."""
        d = asdict(self)
        d["vignetting_coeffs"] = list(self.vignetting_coeffs)
        return d

    def replace(self, **changes: Any) -> PhotometricParams:
        """A validated copy with ``changes``; unknown names raise ``ValueError``."""
        _check_keys(changes, "PhotometricParams.replace")
        return replace(self, **changes)


def _choice(key: str, value: Any, valid: tuple[str, ...]) -> None:
    if value not in valid:
        raise ValueError(f"{key} must be one of {', '.join(valid)}, got {value!r}")


def _number(key: str, value: Any, lo: float | None = None, hi: float | None = None,
            open_lo: bool = False, open_hi: bool = False) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if ok and lo is not None:
        ok = value > lo if open_lo else value >= lo
    if ok and hi is not None:
        ok = value < hi if open_hi else value <= hi
    if not ok:
        rng = f"{'(' if open_lo else '['}{lo}, {hi}{')' if open_hi else ']'}"
        raise ValueError(f"{key} must be a finite number in {rng}, got {value!r}")


_FIELDS = tuple(f.name for f in fields(PhotometricParams))


def _check_keys(data: dict[str, Any], source: str, extra: tuple[str, ...] = ()) -> None:
    unknown = [k for k in data if k not in _FIELDS and k not in extra]
    if unknown:
        raise ValueError(f"{source}: unknown key {unknown[0]!r}; valid keys: "
                         f"{', '.join(extra + _FIELDS)}")


def photometric_preset_names() -> list[str]:
    """Names of the presets in ``configs/photometric/`` (file stems)."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.yaml"))


def _read_preset(name: str) -> dict[str, Any]:
    if name not in photometric_preset_names():
        raise ValueError(f"unknown photometric preset {name!r}; expected one of "
                         f"{', '.join(photometric_preset_names())}")
    path = PRESET_DIR / f"{name}.yaml"
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping of photometric fields, got {data!r}")
    return data


def photometric_from_dict(data: dict[str, Any] | str | None, source: str = "photometric",
                          base_dir: Path | None = None) -> PhotometricParams:
    """Parameters from a ``photometric:`` config section.

    Args:
        data: a preset name, ``None`` (the default preset) or a mapping with an optional
            ``preset`` (default :data:`DEFAULT_PRESET`) and field overrides.
        source: names the section in error messages (e.g. ``"fleer.yaml: photometric"``).
        base_dir: folder that a relative ``crf_file`` is relative to.

    Raises:
        ValueError: ``"<source>: <key> ..."`` for unknown keys, presets or bad values.
    """
    if data is None or isinstance(data, str):
        data = {"preset": data or DEFAULT_PRESET}
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a preset name or a mapping, got {data!r}")
    _check_keys(data, source, extra=("preset",))
    try:
        preset = data.get("preset", DEFAULT_PRESET)
        if not isinstance(preset, str):
            raise ValueError(f"preset must be a preset name, got {preset!r}")
        base = _read_preset(preset)
        _check_keys(base, f"{PRESET_DIR / preset}.yaml")
        merged = {**base, **{k: v for k, v in data.items() if k != "preset"}}
        if "vignetting_coeffs" in merged and isinstance(merged["vignetting_coeffs"], list):
            merged["vignetting_coeffs"] = tuple(merged["vignetting_coeffs"])
        crf = merged.get("crf_file")
        if isinstance(crf, str) and not Path(crf).is_absolute():
            merged["crf_file"] = str((base_dir or PRESET_DIR) / crf)
        return PhotometricParams(**merged)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{source}: {err}") from None


def photometric_preset(name: str = DEFAULT_PRESET) -> PhotometricParams:
    """The preset ``name`` (``ValueError`` lists the valid ones)."""
    return photometric_from_dict({"preset": name}, source="photometric")
