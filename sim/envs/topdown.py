"""``rgb_array`` rendering of the environments: a top-down map of the room beside the panoramas.

:class:`TopDownView` draws (numpy + cv2 only, ~1 ms per frame) the floor of a scene seen from
above with x to the right and y up: furniture footprints (grey), ground features (brown), the home
pose or map nodes, the trajectory so far and the robot's current pose (disc of its radius with a
heading line). To the right of the map it stacks the panoramas given (current view, snapshot),
each scaled to the panel width and labelled.

The static background is drawn once; every frame copies it and draws the dynamic parts.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

__all__ = ["TopDownView"]

_FLOOR = (236, 236, 230)
_WALL = (60, 60, 60)
_FURNITURE = (150, 150, 150)
_GROUND = (190, 150, 110)
_HOME = (30, 160, 60)
_ROBOT = (210, 50, 40)
_PATH = (40, 90, 220)
_NODE = (120, 120, 200)
_TEXT = (20, 20, 20)


class TopDownView:
    """Top-down drawing of one scene.

    Args:
        extent: ``(xmin, xmax, ymin, ymax)`` of the floor, m.
        footprints: obstacle rectangles (objects with ``x, y, yaw, hx, hy`` in m / rad).
        ground: ``(centre [3], half extents [3])`` AABBs of ground features, m.
        robot_radius: radius of the robot disc, m.
        map_height: height of the map panel in pixels (the width follows the room's aspect).
        panel_width: width of the panorama panel in pixels.
    """

    def __init__(
        self,
        extent: Sequence[float],
        footprints: Sequence[object] = (),
        ground: Sequence[tuple[np.ndarray, np.ndarray]] = (),
        robot_radius: float = 0.165,
        map_height: int = 360,
        panel_width: int = 432,
    ) -> None:
        x0, x1, y0, y1 = (float(v) for v in extent)
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f"extent must be (xmin, xmax, ymin, ymax) with positive size, got {extent!r}")
        self.extent = (x0, x1, y0, y1)
        self.margin = 10
        self.scale = (map_height - 2 * self.margin) / (y1 - y0)  # pixels per metre
        self.map_w = int(round((x1 - x0) * self.scale)) + 2 * self.margin
        self.map_h = int(map_height)
        self.panel_w = int(panel_width)
        self.robot_radius = float(robot_radius)
        bg = np.full((self.map_h, self.map_w, 3), 255, dtype=np.uint8)
        cv2.rectangle(bg, self.px(x0, y1), self.px(x1, y0), _FLOOR, -1)
        for c, h in ground:
            cv2.rectangle(
                bg, self.px(c[0] - h[0], c[1] + h[1]), self.px(c[0] + h[0], c[1] - h[1]), _GROUND, -1
            )
        for f in footprints:
            cs, sn = math.cos(f.yaw), math.sin(f.yaw)
            corners = [
                (f.x + cs * u - sn * v, f.y + sn * u + cs * v)
                for u, v in ((-f.hx, -f.hy), (f.hx, -f.hy), (f.hx, f.hy), (-f.hx, f.hy))
            ]
            cv2.fillPoly(bg, [np.array([self.px(*p) for p in corners], dtype=np.int32)], _FURNITURE)
        cv2.rectangle(bg, self.px(x0, y1), self.px(x1, y0), _WALL, 2)
        self._bg = bg

    def px(self, x: float, y: float) -> tuple[int, int]:
        """Pixel ``(column, row)`` of the world point ``(x, y)`` (m)."""
        x0, _, _, y1 = self.extent
        return (
            int(round(self.margin + (x - x0) * self.scale)),
            int(round(self.margin + (y1 - y) * self.scale)),
        )

    def _pose(self, img: np.ndarray, pose: Sequence[float], color: tuple[int, int, int], fill: bool) -> None:
        x, y, yaw = pose[0], pose[1], pose[2]
        r = max(2, int(round(self.robot_radius * self.scale)))
        c = self.px(x, y)
        cv2.circle(img, c, r, color, -1 if fill else 2, lineType=cv2.LINE_AA)
        tip = self.px(
            x + 1.6 * self.robot_radius * math.cos(yaw), y + 1.6 * self.robot_radius * math.sin(yaw)
        )
        cv2.line(img, c, tip, (0, 0, 0) if fill else color, 2, lineType=cv2.LINE_AA)

    def draw_map(
        self,
        pose: Sequence[float] | None = None,
        trajectory: Sequence[Sequence[float]] = (),
        home: Sequence[float] | None = None,
        goal_radius: float = 0.0,
        nodes: np.ndarray | None = None,
        highlight: Sequence[int] = (),
    ) -> np.ndarray:
        """The map panel alone: uint8 ``[map_h, map_w, 3]`` RGB.

        Args:
            pose: current ``(x, y, yaw)`` (m, rad), drawn filled.
            trajectory: past ``(x, y, ...)`` points (m), drawn as a polyline.
            home: home ``(x, y, yaw)``, drawn as an outline with a ``goal_radius`` circle.
            nodes: ``[n, 2]`` map node positions (m), drawn as dots; ``highlight`` indices ringed.
        """
        img = self._bg.copy()
        if nodes is not None:
            for k, (x, y) in enumerate(np.asarray(nodes)[:, :2]):
                cv2.circle(img, self.px(x, y), 3, _NODE, -1)
                if k in highlight:
                    cv2.circle(img, self.px(x, y), 7, _HOME, 2)
        if home is not None:
            if goal_radius > 0:
                cv2.circle(
                    img,
                    self.px(home[0], home[1]),
                    max(1, int(round(goal_radius * self.scale))),
                    _HOME,
                    1,
                    lineType=cv2.LINE_AA,
                )
            self._pose(img, home, _HOME, fill=False)
        if len(trajectory) > 1:
            pts = np.array([self.px(p[0], p[1]) for p in trajectory], dtype=np.int32)
            cv2.polylines(img, [pts], False, _PATH, 2, lineType=cv2.LINE_AA)
        if pose is not None:
            self._pose(img, pose, _ROBOT, fill=True)
        return img

    def _panel(self, panoramas: Sequence[tuple[str, np.ndarray]]) -> np.ndarray:
        panel = np.full((self.map_h, self.panel_w, 3), 255, dtype=np.uint8)
        row = 6
        for label, pano in panoramas:
            p = np.asarray(pano)
            if p.dtype != np.uint8:
                p = (np.clip(p, 0.0, 1.0) * 255).astype(np.uint8)
            if p.ndim == 2:
                p = np.repeat(p[:, :, None], 3, axis=2)
            h = max(1, int(round(p.shape[0] * self.panel_w / p.shape[1])))
            if row + 16 + h > self.map_h:
                break
            cv2.putText(panel, label, (4, row + 11), cv2.FONT_HERSHEY_SIMPLEX, 0.4, _TEXT, 1, cv2.LINE_AA)
            row += 16
            panel[row : row + h] = cv2.resize(p, (self.panel_w, h), interpolation=cv2.INTER_NEAREST)
            row += h + 6
        return panel

    def draw(
        self, panoramas: Sequence[tuple[str, np.ndarray]] = (), text: str = "", **map_args
    ) -> np.ndarray:
        """Map panel (see :meth:`draw_map` for ``map_args``) beside the labelled panoramas, with
        an optional status line; uint8 ``[map_h, map_w + panel_w, 3]`` RGB."""
        img = np.concatenate([self.draw_map(**map_args), self._panel(panoramas)], axis=1)
        if text:
            cv2.putText(
                img,
                text,
                (self.map_w + 4, self.map_h - 8),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.4,
                _TEXT,
                1,
                cv2.LINE_AA,
            )
        return img
