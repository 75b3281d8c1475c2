"""The world both environments drive in: a built scene, the robot in it, and its panorama camera.

:class:`RobotWorld` builds the scene with the cleaning robot of :mod:`sim.robot` attached, under
the *current* variant B (a ground-feature variant is built in, so the robot drives over it). Views
under another variant A (the homing snapshot, the localization map) come from
:meth:`RobotWorld.render_at`: the robot is placed at the pose, the model is switched to A, one
panorama is rendered and the model is switched back to B. If A's ground features differ from B's,
A has its own world (a second build with its own renderer) so the geometry matches.

Units: metres, radians, seconds.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import mujoco
import numpy as np

from sim.robot import Robot, RobotHandles, add_robot
from sim.robot.rotations import up_in_body
from sim.world.builder import Scene, build_scene
from sim.world.ground import GROUND_PREFIX

__all__ = ["RobotWorld", "CROP_ENV"]

ROBOT_NAME = "robot"
#: environment switch of the robot renderer's face cropping (``0``: whole faces; default on)
CROP_ENV = "PANONAV_CROP_FACES"


class _Built:
    """One compiled scene with the robot; the renderer of the robot's cube cameras is created on
    first use, so a process can build worlds and fork (vector envs) before any GL context exists."""

    def __init__(self, scene: str, seed: int | None, variant: str | None, face_size: int) -> None:
        holder: list[RobotHandles] = []

        def hook(spec: mujoco.MjSpec) -> None:
            holder.append(add_robot(spec, ROBOT_NAME))

        self.scene: Scene = build_scene(scene, seed, variant=variant, robot=hook, face_size=face_size)
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        self.robot = Robot(self.model, self.data, holder[0])
        self.face_size = face_size
        self._renderer = None

    @property
    def renderer(self):
        """The :class:`~sim.render.renderer.PanoramaRenderer` (created on first access). It crops
        each face to the pixels the panorama reads (``crop_faces``, the closed loop's speed) unless
        the environment has ``PANONAV_CROP_FACES=0`` (whole faces: the renders of the homing
        figures measured before cropping, equal but for about 0.03 % edge pixels)."""
        if self._renderer is None:
            from sim.render.renderer import PanoramaRenderer

            self._renderer = PanoramaRenderer(
                self.model, list(self.robot.handles.camera_names), face_size=self.face_size,
                crop_faces=os.environ.get(CROP_ENV, "1").strip() != "0",
            )
        return self._renderer

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _place(b: _Built, x: float, y: float, yaw: float, settle_s: float) -> None:
    """:meth:`Robot.set_pose` with every velocity of the model zeroed before the settling."""
    m, d = b.model, b.data
    b.robot.set_pose(x, y, yaw, settle_s=0.0)
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    b.robot.stop(settle_s)
    mujoco.mj_forward(m, d)


class RobotWorld:
    """Scene + robot + renderer under the current variant, and views under a reference variant.

    Args:
        scene: shipped scene name or spec path.
        seed: scene seed override (None = the spec's).
        current_variant: variant B the robot drives and looks in (None = the same as A).
        reference_variant: variant A of reference views (None = the scene's first variant).
        fmt: panorama format name of every rendered view.
        face_size: cube-face size of the renderers, pixels.
        photometric: photometric camera preset name: views are linear radiance taken through
            the camera model (:mod:`sim.render.radiance`; noise seeded by a per-world frame
            counter, so the same calls give the same images); None = the renderer's images, or
            the default preset when the renderer yields radiance (baked lighting).

    Raises:
        ValueError: unknown scene or variant (the message lists the valid names).
    """

    def __init__(
        self,
        scene: str,
        seed: int | None,
        current_variant: str | None,
        reference_variant: str | None,
        fmt: str = "pano288",
        face_size: int = 128,
        *,
        photometric: str | None = None,
    ) -> None:
        self.fmt = fmt
        self._photometric = photometric
        self._capture = None
        self._frames = 0
        self._noise_seed = 0
        #: world up in the body frame at each pose of the last :meth:`render_at` call, float64 ``[n, 3]``
        self.reference_up = np.zeros((0, 3))
        self._main = _Built(scene, seed, current_variant, face_size)
        sc = self._main.scene
        self.current_variant = current_variant or reference_variant or sc.built_variant
        self.reference_variant = reference_variant or sc.variants[0]
        ref_spec = sc.variant_spec(self.reference_variant)  # raises for unknown names
        cur_spec = sc.variant_spec(self.current_variant)
        self._ref = self._main
        if ref_spec["ground"] != cur_spec["ground"]:
            self._ref = _Built(scene, seed, self.reference_variant, face_size)
        self._ref.scene.apply_variant(self._ref.model, self.reference_variant)
        sc.apply_variant(self._main.model, self.current_variant)
        m = self.model
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, self.robot.handles.free_joint)
        self._vadr = int(m.jnt_dofadr[jid])

    # ------------------------------------------------------------------ parts
    @property
    def scene(self) -> Scene:
        """The built scene (current variant)."""
        return self._main.scene

    @property
    def model(self) -> mujoco.MjModel:
        return self._main.model

    @property
    def data(self) -> mujoco.MjData:
        return self._main.data

    @property
    def robot(self) -> Robot:
        return self._main.robot

    @property
    def robot_radius(self) -> float:
        """The robot's shell radius, m."""
        return self.robot.params.radius

    def ground_geoms(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(centre [3], half extents [3])`` world AABBs of the ground-feature geoms (m)."""
        m, d = self.model, self.data
        out = []
        for g in range(m.ngeom):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
            if name.startswith(GROUND_PREFIX):
                centre = d.geom_xpos[g] + d.geom_xmat[g].reshape(3, 3) @ m.geom_aabb[g, :3]
                half = np.abs(d.geom_xmat[g].reshape(3, 3)) @ m.geom_aabb[g, 3:]
                out.append((centre.copy(), half.copy()))
        return out

    # ------------------------------------------------------------------ state
    def reset(self, x: float, y: float, yaw: float, settle_s: float = 0.2,
              noise_seed: int | None = None) -> None:
        """Reset the simulation state and place the robot at ``(x, y, yaw)`` at rest.

        ``noise_seed``: the camera noise of the frames that follow is drawn from
        ``(noise_seed, frame number)``, frames counted from this reset (the environments pass a
        number drawn from their ``np_random``, so a seeded reset repeats its observations)."""
        self._frames = 0
        self._noise_seed = 0 if noise_seed is None else int(noise_seed)
        mujoco.mj_resetData(self.model, self.data)
        _place(self._main, x, y, yaw, settle_s)

    def step(self, v: float, omega: float, duration_s: float) -> None:
        """Hold ``(v m/s, omega rad/s)`` for ``duration_s`` of simulated time (2 ms steps)."""
        n = max(1, int(round(duration_s / self.model.opt.timestep)))
        self.robot.step_command(v, omega, n)
        mujoco.mj_forward(self.model, self.data)

    def pose(self) -> np.ndarray:
        """float64 ``[3]``: ``(x, y, yaw)`` of the robot, m, m, rad."""
        return np.array(self.robot.pose(), dtype=np.float64)

    def wheel_travel(self) -> np.ndarray:
        """The wheel encoders (:meth:`sim.robot.Robot.wheel_travel`): distance rolled by the left and
        right wheel since the last :meth:`reset`, float64 ``[2]``, m."""
        return self.robot.wheel_travel()

    def speed(self) -> float:
        """Speed of the fastest point of the shell in the floor plane, m/s (|v| + |omega| r)."""
        qv = self.data.qvel[self._vadr : self._vadr + 6]
        return float(math.hypot(qv[0], qv[1]) + abs(qv[5]) * self.robot_radius)

    def in_collision(self) -> bool:
        """True if the robot touches a wall or furniture (:meth:`sim.robot.Robot.in_collision`:
        anything that is not ground and does not hold the robot up)."""
        return self.robot.in_collision()

    def _view(self, built: _Built, variant: str) -> np.ndarray:
        """One panorama of ``built`` at its state: the renderer's image, or radiance through the
        photometric camera (``"variant"`` exposure: metered on the variant's first view;
        ``"setting"``: on the first view of any variant)."""
        from sim.render.radiance import PhotometricCapture, render_radiance, yields_radiance

        r = built.renderer
        if built.scene.bake is not None:  # the robot and moved bodies: shaded where they are now
            built.scene.bake.shade_dynamic(built.scene, built.data)
        if self._photometric is None and not yields_radiance(r):
            return r.render(built.data, self.fmt)
        if self._capture is None:
            from sim.camera.photometric import photometric_preset

            self._capture = PhotometricCapture(photometric_preset(self._photometric or "fleer"))
        rad = render_radiance(r, built.data, self.fmt)
        key = (self.fmt,) if self._capture.params.exposure_mode == "setting" else (variant, self.fmt)
        if self._capture.needs_reference(key):
            self._capture.meter(key, self.fmt, rad)
        self._frames += 1
        rng = np.random.default_rng([self._noise_seed, self._frames])
        return self._capture.frame(rad, self.fmt, rng, key)

    def render(self) -> np.ndarray:
        """The current panorama under the current variant (a new array)."""
        return self._view(self._main, self.current_variant)

    def render_at(self, poses: Sequence[tuple[float, float, float]], settle_s: float = 0.2) -> np.ndarray:
        """Panoramas under the reference variant with the robot at rest at each pose.

        The current simulation state is lost (call :meth:`reset` afterwards). The robot's rest
        tilt at each pose is kept in :attr:`reference_up` (world up in the body frame, float64
        ``[n, 3]``: what its accelerometer measured when the view was taken).

        Returns:
            ``[n, *format shape]`` uint8 panoramas.
        """
        ref = self._ref
        if ref is self._main:
            self.scene.apply_variant(self.model, self.reference_variant)
        try:
            out, ups = [], []
            for x, y, yaw in poses:
                mujoco.mj_resetData(ref.model, ref.data)
                _place(ref, float(x), float(y), float(yaw), settle_s)
                out.append(self._view(ref, self.reference_variant))
                ups.append(up_in_body(ref.robot.pose()[2], *ref.robot.tilt()))
        finally:
            if ref is self._main:
                self.scene.apply_variant(self.model, self.current_variant)
        self.reference_up = np.array(ups, dtype=np.float64).reshape(-1, 3)
        return np.stack(out)

    # ------------------------------------------------------------------ geometry
    def is_free(self, x: float, y: float, clearance: float = 0.0) -> bool:
        """Whether the robot's disc (plus ``clearance``, m) fits at ``(x, y)``."""
        return self.scene.is_free(float(x), float(y), self.robot_radius + clearance)

    def segment_free(self, a: Sequence[float], b: Sequence[float], step: float = 0.05) -> bool:
        """Whether the robot's disc fits everywhere on the straight segment ``a -> b`` (m)."""
        n = max(2, int(math.ceil(math.dist(a[:2], b[:2]) / step)) + 1)
        return all(
            self.is_free(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])) for t in np.linspace(0.0, 1.0, n)
        )

    def close(self) -> None:
        """Free the GL resources (idempotent)."""
        self._main.close()
        if self._ref is not self._main:
            self._ref.close()
