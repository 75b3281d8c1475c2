"""The five-face pinhole cube rig that stands in for the fisheye: geometry and MjSpec cameras.

Mount frame: origin = optical centre, x = robot forward, y = left, z = up (fisheye optical axis).
Faces, in buffer order: up (+z), front (+x), left (+y), back (-x), right (-y). Each face is a
MuJoCo camera (looking along its own -z, image up = its +y) with ``fovy`` a little over 90 deg so
bilinear sampling near a seam stays inside one face.

In the offscreen buffer the faces lie side by side, face ``k`` in pixel columns
``[k*S, (k+1)*S)``; :func:`face_pixel` gives the buffer coordinates of a mount-frame direction with
rows counted as ``mjr_readPixels`` returns them (row 0 = BOTTOM of the face image).
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["FACE_NAMES", "FACE_AXES", "DEFAULT_FOVY_DEG", "add_cube_cameras", "face_pixel",
           "configure_visual", "buffer_size"]

FACE_NAMES: tuple[str, ...] = ("up", "front", "left", "back", "right")
DEFAULT_FOVY_DEG = 95.0

# Rows: camera x (image right), camera y (image up), camera z (= minus viewing direction),
# each as a mount-frame vector; one 3x3 matrix per face.
FACE_AXES: np.ndarray = np.array([
    [[0, 1, 0], [1, 0, 0], [0, 0, -1]],    # up: looks +z, image up = forward
    [[0, -1, 0], [0, 0, 1], [-1, 0, 0]],   # front: looks +x
    [[1, 0, 0], [0, 0, 1], [0, -1, 0]],    # left: looks +y
    [[0, 1, 0], [0, 0, 1], [1, 0, 0]],     # back: looks -x
    [[-1, 0, 0], [0, 0, 1], [0, 1, 0]],    # right: looks -y
], dtype=np.float64)
FACE_AXES.setflags(write=False)


def _face_quat(k: int) -> np.ndarray:
    mat = FACE_AXES[k].T.copy()  # columns = camera axes in the body frame
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.reshape(-1))
    return quat


def add_cube_cameras(body: mujoco.MjsBody, prefix: str,
                     fovy_deg: float = DEFAULT_FOVY_DEG) -> list[str]:
    """Add the five cube-face cameras to ``body`` of an ``mujoco.MjSpec``.

    Args:
        body: the camera mount body (its frame is the mount frame described above).
        prefix: camera name prefix; names are ``f"{prefix}{face}"`` for face in :data:`FACE_NAMES`.
        fovy_deg: vertical (= horizontal, the faces are square) field of view, in (90, 120) deg.

    Returns:
        The five camera names in face order (up, front, left, back, right).
    """
    if not 90.0 < float(fovy_deg) < 120.0:
        raise ValueError(f"fovy_deg must lie in (90, 120) so the faces overlap, got {fovy_deg}")
    names = []
    for k, face in enumerate(FACE_NAMES):
        name = f"{prefix}{face}"
        body.add_camera(name=name, pos=[0.0, 0.0, 0.0], quat=_face_quat(k), fovy=float(fovy_deg))
        names.append(name)
    return names


def buffer_size(face_size: int) -> tuple[int, int]:
    """Offscreen buffer ``(width, height)`` in pixels holding the five faces side by side."""
    return 5 * int(face_size), int(face_size)


def configure_visual(spec: mujoco.MjSpec, face_size: int = 128, shadowsize: int = 512) -> None:
    """Set the spec's visual options for fast cube rendering (call before ``spec.compile()``).

    Offscreen buffer large enough for 5 faces, MSAA off (``offsamples = 0``), a small shadow map.
    :class:`~sim.render.renderer.PanoramaRenderer` also enlarges these on a compiled model if
    needed, so builders may skip this; it is the recommended place to set them.
    """
    w, h = buffer_size(face_size)
    vis = spec.visual
    vis.global_.offwidth = max(int(vis.global_.offwidth), w)
    vis.global_.offheight = max(int(vis.global_.offheight), h)
    vis.quality.offsamples = 0
    vis.quality.shadowsize = int(shadowsize)


def face_pixel(directions: np.ndarray, face_size: int,
               fovy_deg: float = DEFAULT_FOVY_DEG) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Buffer coordinates of mount-frame directions.

    Args:
        directions: float64 ``[N, 3]`` (need not be unit).
        face_size: face edge ``S`` in pixels.
        fovy_deg: the faces' field of view.

    Returns:
        ``(x, y, face)``: float64 ``[N]`` buffer column (pixel centres at integers, face ``k``
        offset by ``k*S``), float64 ``[N]`` buffer row (row 0 = bottom, as read back), int ``[N]``
        face index. Each direction goes to the face whose viewing axis is closest.
    """
    d = np.asarray(directions, dtype=np.float64)
    view = -FACE_AXES[:, 2, :]                     # [5, 3] viewing directions
    face = np.argmax(d @ view.T, axis=1)
    ax = FACE_AXES[face]                           # [N, 3, 3]
    depth = np.einsum("nj,nj->n", d, -ax[:, 2])
    a = np.einsum("nj,nj->n", d, ax[:, 0]) / depth
    b = np.einsum("nj,nj->n", d, ax[:, 1]) / depth
    t = np.tan(np.deg2rad(fovy_deg) / 2.0)
    s = float(face_size)
    x = (a / t + 1.0) * 0.5 * s - 0.5 + face * s
    y = (b / t + 1.0) * 0.5 * s - 0.5
    return x, y, face
