"""Capture poses for hardware capture: a YAML poses file, completed by operator prompts.

A poses file names the grid the camera is carried over (on a gantry, a trolley or by hand) and,
optionally, the measured position of each node::

    setting: lab-hw               # dataset setting name (lower-case, '-' joined)
    split: test                   # training | validation | test
    variant: day                  # appearance label of this capture (illumination)
    grid: {layout: square, spacing: 0.25, nx: 3, ny: 2}    # as in dataset specs (metres)
    origin: [0.0, 0.0]            # world (x, y) of node (0, 0), metres (default [0, 0])
    headings_deg: [0]             # camera headings per node, turned with the PTU's pan axis
    positions:                    # optional, metres relative to node (0, 0): "ix,iy": [x, y]
      "0,0": [0.0, 0.0]
      "1,0": [0.252, -0.003]

A node without a listed position is prompted for when the capture reaches it: the operator
places the camera and presses Enter (planned position) or types the measured ``x y``. Prompted
positions are stored in the output folder (``poses.json``, written atomically), so a resumed
capture asks only for nodes not yet captured.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim.capture.plan import grid_positions
from sim.capture.spec import GridSpec, validate_spec
from vpr.data.atomic import atomic_write_bytes
from vpr.data.config import load_yaml

__all__ = ["PoseFile", "load_poses", "NodePositions"]

_KEYS = ("setting", "split", "variant", "grid", "origin", "headings_deg", "positions", "description")


@dataclass(frozen=True)
class PoseFile:
    """A validated poses file (lengths in metres, angles in degrees)."""

    setting: str
    split: str
    variant: str
    grid: GridSpec
    origin: tuple[float, float]
    headings_deg: tuple[float, ...]
    positions: dict[tuple[int, int], tuple[float, float]] = field(default_factory=dict)
    source: str = "<poses>"

    def planned(self) -> dict[tuple[int, int], tuple[float, float]]:
        """Planned (x, y) of every node, row-major (``iy`` outer, ``ix`` inner)."""
        ix, iy, x, y = grid_positions(self.grid)
        return {(int(a), int(b)): (round(float(c), 9), round(float(d), 9))
                for a, b, c, d in zip(ix, iy, x, y, strict=True)}


def _fail(src: str, key: str, msg: str) -> ValueError:
    return ValueError(f"{src}: {key}: {msg}")


def load_poses(path: str | Path) -> PoseFile:
    """Load and check a poses file (see the module docstring).

    Raises:
        ValueError: unreadable file, unknown key (listing the valid ones), bad value (naming the
            key and what was expected), a position for a node outside the grid.
    """
    p = Path(path)
    raw = load_yaml(p)
    src = str(p)
    if not isinstance(raw, dict):
        raise ValueError(f"{src}: expected a mapping with keys {', '.join(_KEYS)}")
    for k in raw:
        if k not in _KEYS:
            raise _fail(src, str(k), f"unknown key; valid keys: {', '.join(_KEYS)}")
    for k in ("setting", "grid"):
        if k not in raw:
            raise _fail(src, k, "missing required key")
    grid = raw["grid"]
    if isinstance(grid, dict):
        grid = {**grid, "origin": [0.0, 0.0]} if "origin" not in grid else grid
    # the dataset spec validator checks names, split and grid with the same rules as generation
    probe = validate_spec({"name": "probe", "settings": [{
        "name": raw["setting"], "split": raw.get("split", "test"), "grid": grid,
        "variants": [raw.get("variant", "default")]}],
        "headings_deg": raw.get("headings_deg", [0])}, src)
    s = probe.settings[0]
    origin = raw.get("origin", [0.0, 0.0])
    if not (isinstance(origin, list) and len(origin) == 2
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in origin)):
        raise _fail(src, "origin", f"expected [x, y] in metres, got {origin!r}")
    g = GridSpec(s.grid.layout, s.grid.spacing, s.grid.nx, s.grid.ny, (0.0, 0.0))
    positions = {}
    pos = raw.get("positions") or {}
    if not isinstance(pos, dict):
        raise _fail(src, "positions", f"expected a mapping \"ix,iy\": [x, y], got {pos!r}")
    for key, val in pos.items():
        try:
            ix, iy = (int(t) for t in str(key).split(","))
        except ValueError:
            raise _fail(src, f"positions.{key}", "expected a node key \"ix,iy\"") from None
        if not (0 <= ix < g.nx and 0 <= iy < g.ny):
            raise _fail(src, f"positions.{key}", f"node outside the {g.nx} x {g.ny} grid")
        if not (isinstance(val, list) and len(val) == 2 and all(isinstance(v, int | float) for v in val)):
            raise _fail(src, f"positions.{key}", f"expected [x, y] in metres, got {val!r}")
        positions[(ix, iy)] = (float(val[0]), float(val[1]))
    return PoseFile(s.name, s.split, s.variants[0].name, g, (float(origin[0]), float(origin[1])),
                    probe.headings_deg, positions, src)


class NodePositions:
    """Node positions of one capture: from the poses file, from ``poses.json`` of an earlier run
    in ``out``, else asked with ``ask(prompt) -> answer`` (``input`` by default).

    Args:
        poses: the poses file.
        out: the capture's output folder (``poses.json`` lives there).
        ask: the operator prompt function; ``None`` = no operator (a missing position raises).
    """

    def __init__(self, poses: PoseFile, out: Path, ask: Callable[[str], str] | None = input) -> None:
        self.poses, self.ask, self.path = poses, ask, Path(out) / "poses.json"
        self.stored: dict[str, list[float]] = {}
        if self.path.is_file():
            try:
                self.stored = json.loads(self.path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as err:
                raise ValueError(f"{self.path}: unreadable stored poses: {err}") from None

    def known(self, node: tuple[int, int]) -> tuple[float, float] | None:
        """The node's position if the file or an earlier run has it."""
        if node in self.poses.positions:
            return self.poses.positions[node]
        v = self.stored.get(f"{node[0]},{node[1]}")
        return (float(v[0]), float(v[1])) if v is not None else None

    def get(self, node: tuple[int, int]) -> tuple[float, float]:
        """The node's position; prompts (and stores the answer) if it is not known yet."""
        have = self.known(node)
        if have is not None:
            return have
        px, py = self.poses.planned()[node]
        if self.ask is None:
            raise ValueError(f"{self.poses.source}: no position for node {node[0]},{node[1]} and no "
                             "operator to ask")
        while True:
            try:
                text = self.ask(f"Place the camera at node ({node[0]}, {node[1]}): x={px:.3f} m, "
                                f"y={py:.3f} m from node (0, 0). Enter = there, or type the measured "
                                "'x y' in metres: ").strip()
            except EOFError:
                raise ValueError(f"operator input ended before node {node[0]},{node[1]}") from None
            if not text:
                xy = (px, py)
                break
            try:
                a, b = (float(t) for t in text.replace(",", " ").split())
            except ValueError:
                continue  # ask again
            xy = (a, b)
            break
        self.stored[f"{node[0]},{node[1]}"] = [xy[0], xy[1]]
        atomic_write_bytes(self.path, json.dumps(self.stored, sort_keys=True).encode())
        return xy


def describe(poses: PoseFile) -> dict[str, Any]:
    """Plain-data summary (for ``--json`` output)."""
    g = poses.grid
    return {"setting": poses.setting, "split": poses.split, "variant": poses.variant,
            "grid": {"layout": g.layout, "spacing": g.spacing, "nx": g.nx, "ny": g.ny},
            "origin": list(poses.origin), "headings_deg": list(poses.headings_deg),
            "positions_listed": len(poses.positions)}
