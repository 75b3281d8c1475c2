"""Read and write OCamCalib calibration files (``calib_results.txt``, Scaramuzza's toolbox).

The file the MATLAB toolbox's "Export data" writes is plain text: ``#`` comment lines and five
data lines, in this order::

    #polynomial coefficients for the DIRECT mapping function (ocam_model.ss in MATLAB) ...
    <n> ss[0] ss[1] ... ss[n-1]
    #polynomial coefficients for the inverse mapping function (ocam_model.invpol in MATLAB) ...
    <m> invpol[0] ... invpol[m-1]
    #center: "row" and "column", starting from 0 (C convention)
    <xc> <yc>
    #affine parameters "c", "d", "e"
    <c> <d> <e>
    #image size: "height" and "width"
    <height> <width>

Coefficients are in ascending powers. This module is written from that format description only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vpr.data.camera_models import OCamModel

__all__ = ["load_ocam_calib", "write_ocam_calib", "fit_invpol"]

_EXPECTED = ("'<n> ss[0..n-1]'", "'<m> invpol[0..m-1]'", "'<xc> <yc>'", "'<c> <d> <e>'",
             "'<height> <width>'")


def _bad(path: Path, msg: str) -> ValueError:
    return ValueError(f"{path}: not an OCamCalib calib_results.txt file: {msg}; expected five data "
                      f"lines {', '.join(_EXPECTED)} between '#' comment lines")


def _floats(path: Path, line: str, k: int) -> list[float]:
    try:
        return [float(t) for t in line.split()]
    except ValueError:
        raise _bad(path, f"data line {k + 1} {line!r} holds a non-number") from None


def load_ocam_calib(path: str | Path, fov_deg: float | None = None) -> OCamModel:
    """Load an OCamCalib ``calib_results.txt`` into an :class:`~sim.camera.models.OCamModel`.

    Args:
        path: the text file.
        fov_deg: field of view to use (degrees); ``None`` = derived from the image bounds.

    Raises:
        ValueError: naming the file and what was expected, for any malformed content.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot read OCamCalib file: {err}") from None
    lines = [ln.strip() for ln in text.splitlines()]
    data = [ln for ln in lines if ln and not ln.startswith("#")]
    if len(data) != 5:
        raise _bad(path, f"found {len(data)} data lines")
    rows = [_floats(path, ln, k) for k, ln in enumerate(data)]
    polys = []
    for k, name in ((0, "ss"), (1, "invpol")):
        vals = rows[k]
        n = int(vals[0]) if vals and float(vals[0]).is_integer() else -1
        if n < 2 or len(vals) != n + 1:
            raise _bad(path, f"line {k + 1} ({name}) must start with its coefficient count followed "
                       f"by that many numbers, got {data[k]!r}")
        polys.append(tuple(vals[1:]))
    if len(rows[2]) != 2:
        raise _bad(path, f"line 3 (center) must hold 2 numbers, got {data[2]!r}")
    if len(rows[3]) != 3:
        raise _bad(path, f"line 4 (affine c d e) must hold 3 numbers, got {data[3]!r}")
    if len(rows[4]) != 2 or not all(float(v).is_integer() and v > 1 for v in rows[4]):
        raise _bad(path, f"line 5 (height width) must hold 2 positive integers, got {data[4]!r}")
    if polys[0][0] >= 0:
        raise _bad(path, f"ss[0] must be negative (OCam's z axis points away from the scene), "
                   f"got {polys[0][0]}")
    height, width = (int(v) for v in rows[4])
    try:
        return OCamModel(ss=polys[0], invpol=polys[1], xc=rows[2][0], yc=rows[2][1],
                         c=rows[3][0], d=rows[3][1], e=rows[3][2], size=(width, height),
                         fov_deg=fov_deg)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def _fmt(vals: tuple[float, ...] | list[float]) -> str:
    return " ".join(f"{v:.12e}" for v in vals)


def write_ocam_calib(model: OCamModel, path: str | Path) -> None:
    """Write ``model`` in the OCamCalib ``calib_results.txt`` format (readable by the toolbox)."""
    w, h = model.size
    text = (
        "#polynomial coefficients for the DIRECT mapping function (ocam_model.ss in MATLAB). "
        "These are used by cam2world\n\n"
        f"{len(model.ss)} {_fmt(model.ss)} \n\n"
        "#polynomial coefficients for the inverse mapping function (ocam_model.invpol in MATLAB). "
        "These are used by world2cam\n\n"
        f"{len(model.invpol)} {_fmt(model.invpol)} \n\n"
        '#center: "row" and "column", starting from 0 (C convention)\n\n'
        f"{model.xc:.12f} {model.yc:.12f}\n\n"
        '#affine parameters "c", "d", "e"\n\n'
        f"{model.c:.12f} {model.d:.12f} {model.e:.12f}\n\n"
        '#image size: "height" and "width"\n\n'
        f"{h} {w}\n\n"
    )
    Path(path).write_text(text, encoding="utf-8")


def fit_invpol(ss: tuple[float, ...] | list[float], max_rho: float, degree: int = 12,
               samples: int = 2000) -> tuple[float, ...]:
    """Least-squares inverse polynomial ``rho(theta)`` for the direct polynomial ``ss``.

    ``theta = atan2(ss(rho), rho)`` (radians, ``-pi/2`` on the optical axis) is sampled for
    ``rho`` in ``[0, max_rho]`` pixels; returns ``degree + 1`` ascending coefficients.
    """
    if max_rho <= 0:
        raise ValueError(f"max_rho must be > 0 pixels, got {max_rho}")
    rho = np.linspace(0.0, float(max_rho), samples)
    theta = np.arctan2(np.polynomial.polynomial.polyval(rho, ss), rho)
    coef = np.polynomial.polynomial.polyfit(theta, rho, degree)
    return tuple(float(c) for c in coef)
