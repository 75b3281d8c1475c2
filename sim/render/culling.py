"""Per-face frustum culling for the five-face cube render: the same pixels, less GL work.

``mjr_render`` hands every geom of the scene to OpenGL for each of the five faces, and llvmpipe
transforms and clips all their vertices on the calling thread, although a geom seen by one face
usually lies wholly outside the other faces' views, and the robot's own parts close under the
camera lie mostly in front of the near plane (a robot primitive costs about 1-2k triangles per
face). :class:`FaceCuller` finds, per face, the geoms whose bounding box lies wholly outside the
face's frustum (outside one of its four side planes or its near plane, with a margin), and
:meth:`FaceCuller.hiding` swaps their ``mjvGeom.type`` to ``mjGEOM_NONE`` for that face's
``mjr_render`` (which then draws nothing for them and keeps the other geoms in their order),
restoring it afterwards.

Why the pixels cannot change: OpenGL discards a triangle that lies wholly outside the clip
volume, so such a geom writes neither colour nor depth; the remaining geoms are drawn in the same
order with the same state (``renderGeom`` sets each geom's material, colour, texture and matrix
itself). The box is the axis-aligned box, in the geom frame, of what the geom's display list
draws (a mesh's vertices; the unit sphere, cylinder or box scaled by the size), so it holds every
vertex; the margin (:data:`MARGIN_RAD` in angle, :data:`MARGIN_M` in distance) covers float32
rounding in GL's transform. Only opaque model geoms of :data:`CULLED_TYPES` are culled; other
types, decor and transparent geoms are always drawn. Do not cull with shadows (a geom outside
the view can cast a shadow into it) or reflections: the renderer culls only without them.

Units: metres, radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

import mujoco
import numpy as np

from sim.render.remap_maps import face_read_rects

__all__ = ["FaceCuller", "CULLED_TYPES", "MARGIN_RAD", "MARGIN_M", "face_bounds", "sampled_bounds",
           "rect_bounds"]

MARGIN_RAD = math.radians(1.0)  # the side planes are opened by this angle (~1.3 px at 128 px)
MARGIN_M = 1e-3  # and a box must clear them by this distance
_NONE = int(mujoco.mjtGeom.mjGEOM_NONE)
_MESH = int(mujoco.mjtGeom.mjGEOM_MESH)
_PRIMITIVES = frozenset(int(t) for t in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID,
                                         mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_BOX))
#: mjvGeom types that may be culled (their drawn extent is known: :func:`_boxes`)
CULLED_TYPES = _PRIMITIVES | {_MESH}


def _boxes(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """float64 ``[ngeom, 3]`` centre and half extents, in the geom frame, of what ``mjr_render``
    draws for each geom: a mesh's vertices (its display list holds them as they are), or the
    unit sphere / cylinder / box display list scaled by the size (``geom_aabb``). NaN for the
    other types (never culled)."""
    centre = np.full((model.ngeom, 3), np.nan)
    half = np.full((model.ngeom, 3), np.nan)
    for g in range(model.ngeom):
        kind = int(model.geom_type[g])
        if kind in _PRIMITIVES:
            centre[g], half[g] = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        elif kind == _MESH and model.geom_dataid[g] >= 0:
            mesh = int(model.geom_dataid[g])
            a, n = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
            v = np.asarray(model.mesh_vert[a:a + n], dtype=np.float64)
            if len(v):
                lo, hi = v.min(axis=0), v.max(axis=0)
                centre[g], half[g] = (lo + hi) / 2.0, (hi - lo) / 2.0
    return centre, half


def face_bounds(fovy_deg: float, n_faces: int = 5) -> np.ndarray:
    """float64 ``[n_faces, 4]`` bounds ``(a0, a1, b0, b1)`` of whole square faces: ``x / d`` and
    ``y / d`` (camera x right, y up, ``d`` the depth in front of the eye) lie in
    ``[-tan(fovy / 2), tan(fovy / 2)]``."""
    t = math.tan(math.radians(float(fovy_deg)) / 2.0)
    return np.tile([-t, t, -t, t], (int(n_faces), 1)).astype(np.float64)


def sampled_bounds(map1: np.ndarray, face_size: int, fovy_deg: float) -> np.ndarray:
    """float64 ``[5, 4]`` bounds ``(a0, a1, b0, b1)`` (as :func:`face_bounds`) of the buffer
    pixels that a bilinear ``cv2.remap`` with the fixed-point map ``map1`` reads in each face
    (:func:`~sim.render.remap_maps.face_read_rects`): the pixels' outer edges, so every pixel
    centre read lies inside. A face it reads nothing from has a row of NaN."""
    return rect_bounds(face_read_rects(map1, int(face_size)), face_size, fovy_deg)


def rect_bounds(rects: np.ndarray, face_size: int, fovy_deg: float) -> np.ndarray:
    """:func:`sampled_bounds` of the read rectangles ``rects`` (int ``[5, 4]``, as
    :func:`~sim.render.remap_maps.face_read_rects` returns them)."""
    s = int(face_size)
    rects = np.asarray(rects, dtype=np.float64)
    t = math.tan(math.radians(float(fovy_deg)) / 2.0)
    out = (rects / s * 2.0 - 1.0) * t  # rows count up from the bottom, as camera y
    out[(rects[:, 1] <= rects[:, 0]) | (rects[:, 3] <= rects[:, 2])] = np.nan
    return out


def _plane_normals(bounds: np.ndarray) -> np.ndarray:
    """float64 ``[k, 5, 3]`` outward unit normals, in the camera frame (x right, y up, looking
    along -z), of each face's four side planes through the eye at its ``bounds`` ``[k, 4]``
    (:func:`face_bounds`), each opened by :data:`MARGIN_RAD`, and of its near plane (last; at
    distance ``znear`` in front of the eye)."""
    b = np.arctan(np.asarray(bounds, dtype=np.float64))
    a0, a1, b0, b1 = (np.tan(b[:, 0] - MARGIN_RAD), np.tan(b[:, 1] + MARGIN_RAD),
                      np.tan(b[:, 2] - MARGIN_RAD), np.tan(b[:, 3] + MARGIN_RAD))
    one, zero = np.ones_like(a0), np.zeros_like(a0)
    # A point p is inside the plane x / d <= a1 (d = -p_z) iff p . (1, 0, a1) <= 0; inside the
    # near plane iff p . (0, 0, 1) + znear <= 0.
    n = np.stack([np.stack([one, zero, a1], -1), np.stack([-one, zero, -a0], -1),
                  np.stack([zero, one, b1], -1), np.stack([zero, -one, -b0], -1),
                  np.stack([zero, zero, one], -1)], axis=1)
    return n / np.linalg.norm(n, axis=2, keepdims=True)


class FaceCuller:
    """Which geoms of a scene each cube face can skip (see the module docstring).

    Args:
        model: the compiled model (its meshes and geom sizes give the boxes).
        camera_ids: the cube cameras' ids, in face order.
        fovy_deg: their common field of view (square faces), degrees.
    """

    def __init__(self, model: mujoco.MjModel, camera_ids: Sequence[int], fovy_deg: float) -> None:
        self.model = model
        self.camera_ids = np.asarray(camera_ids, dtype=np.int64)
        self.fovy_deg = float(fovy_deg)
        self._centre, self._half = _boxes(model)
        self._full = _plane_normals(face_bounds(self.fovy_deg, len(self.camera_ids)))
        self._planes: dict[bytes, np.ndarray] = {}  # planes of the bounds seen, by their bytes

    def outside(self, data: mujoco.MjData, geom_ids: np.ndarray, znear: float,
                bounds: np.ndarray | None = None) -> np.ndarray:
        """bool ``[n_faces, n]``: model geom ``geom_ids[j]`` (int ``[n]``) lies wholly outside face
        ``k``'s view frustum (its four side planes or its near plane at ``znear`` metres, as
        ``mjvGLCamera.frustum_near``) at the poses in ``data`` (after kinematics). ``bounds``
        (``[n_faces, 4]``, :func:`face_bounds` / :func:`sampled_bounds`; default the whole faces)
        narrows each face's side planes to a part of it; a face with NaN bounds has every geom
        outside. Geoms without a box (:func:`_boxes`) are never outside."""
        ids = np.asarray(geom_ids, dtype=np.int64)
        cams = self.camera_ids
        planes = self._full
        empty = np.zeros(len(cams), dtype=bool)
        if bounds is not None:
            bounds = np.asarray(bounds, dtype=np.float64)
            if bounds.shape != (len(cams), 4):
                raise ValueError(f"bounds must have shape {(len(cams), 4)}, got {bounds.shape}")
            empty = np.isnan(bounds).any(axis=1)
            key = bounds.tobytes()
            if key not in self._planes:
                self._planes[key] = _plane_normals(
                    np.where(empty[:, None], face_bounds(self.fovy_deg, len(cams)), bounds))
            planes = self._planes[key]
        rot = data.geom_xmat[ids].reshape(-1, 3, 3)                  # columns: geom axes in world
        centre = data.geom_xpos[ids] + (rot @ self._centre[ids][:, :, None])[:, :, 0]   # [n, 3]
        axes = rot * self._half[ids][:, None, :]                      # half-extent vectors [n, 3, 3]
        # World normals of every face's planes, [k * 5, 3]; the planes pass through the eye
        # (the near plane znear in front of it).
        normals = (data.cam_xmat[cams].reshape(-1, 3, 3) @ planes.transpose(0, 2, 1)).transpose(0, 2, 1)
        offset = np.einsum("kpi,ki->kp", normals, data.cam_xpos[cams])
        offset[:, -1] -= float(znear)
        normals = normals.reshape(-1, 3)
        dist = normals @ centre.T - offset.reshape(-1, 1)                # [k * 5, n] signed
        # The box's half width along a normal: sum_j |n . axis_j|.
        reach = np.abs(normals @ axes.transpose(1, 0, 2).reshape(3, -1)).reshape(len(normals), -1, 3)
        clear = (dist - reach.sum(axis=2) > MARGIN_M).reshape(len(cams), -1, len(ids))
        known = np.isfinite(dist).reshape(len(cams), -1, len(ids)).all(axis=1)
        return (clear.any(axis=1) | empty[:, None]) & known

    @staticmethod
    @contextmanager
    def hiding(geoms: Sequence) -> Iterator[Callable[[np.ndarray], None]]:
        """Within the block, ``hide(mask)`` (bool ``[len(geoms)]``) makes the ``mjvGeom`` objects
        ``geoms[j]`` with ``mask[j]`` set draw nothing (``type = mjGEOM_NONE``) and shows the
        others again (only the geoms whose state changes are touched, so consecutive faces pay for
        their difference); every type is restored afterwards."""
        types = [g.type for g in geoms]
        hidden = np.zeros(len(geoms), dtype=bool)

        def hide(mask: np.ndarray) -> None:
            mask = np.asarray(mask, dtype=bool)
            if mask.shape != hidden.shape:
                raise ValueError(f"mask must have shape {hidden.shape}, got {mask.shape}")
            for j in np.flatnonzero(mask & ~hidden):
                geoms[j].type = _NONE
            for j in np.flatnonzero(hidden & ~mask):
                geoms[j].type = types[j]
            hidden[:] = mask

        try:
            yield hide
        finally:
            for j in np.flatnonzero(hidden):
                geoms[j].type = types[j]
