"""The simulated cleaning robot: build, level stance, driving, tilt on ground features, rendering."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.robot import Robot, RobotHandles, add_robot, compose_rotation, decompose_rotation
from sim.robot.rotations import up_in_body
from sim.world.ground import add_ground_feature

RAMP_DEG = 5.0
RAMP_FOOT, RAMP_RUN = 1.2, 1.5            # ramp foot line at x = 1.2 m, 1.5 m horizontal run
THRESHOLD_X, THRESHOLD_H = 0.5, 0.012


def _world(features: tuple[tuple[str, dict], ...] = (), cameras: bool = False,
           walls: bool = False, ring: bool = False,
           pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
           ) -> tuple[mujoco.MjModel, mujoco.MjData, Robot, RobotHandles]:
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1],
                            rgba=[0.1, 0.1, 0.1, 1])
    for kind, params in features:
        add_ground_feature(spec, kind, **params)
    if walls:
        spec.worldbody.add_geom(name="wall", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 2, 0.5],
                                pos=[1.0, 0, 0.5])
    if ring:
        _add_horizon_ring(spec)
    handles = add_robot(spec, pose=pose, cameras=cameras)
    model = spec.compile()
    data = mujoco.MjData(model)
    return model, data, Robot(model, data, handles), handles


def _ramp_world(ramp_deg: float = RAMP_DEG, **kw):
    return _world((("threshold", {"pos": (THRESHOLD_X, 0.0), "height": THRESHOLD_H}),
                   ("ramp", {"pos": (RAMP_FOOT, 0.0), "angle": math.radians(ramp_deg),
                             "length": RAMP_RUN, "width": 2.0, "plateau": 0.6})), **kw)


# ---------------------------------------------------------------------------- orientation
angles = st.floats(-1.4, 1.4, allow_nan=False)


@given(yaw=st.floats(-3.1, 3.1), tilt_x=angles, tilt_y=angles)
@settings(max_examples=200, deadline=None)
def test_decompose_inverts_compose(yaw: float, tilt_x: float, tilt_y: float) -> None:
    out = decompose_rotation(compose_rotation(yaw, tilt_x, tilt_y))
    np.testing.assert_allclose(out, (yaw, tilt_x, tilt_y), atol=1e-9)


@given(yaw=st.floats(-3.1, 3.1), tilt_x=angles, tilt_y=angles)
@settings(max_examples=50, deadline=None)
def test_compose_is_a_rotation_and_decompose_round_trips(yaw: float, tilt_x: float, tilt_y: float) -> None:
    r = compose_rotation(yaw, tilt_x, tilt_y)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(compose_rotation(*decompose_rotation(r)), r, atol=1e-12)


@given(yaw=st.floats(-3.1, 3.1), tilt_x=angles, tilt_y=angles)
@settings(max_examples=50, deadline=None)
def test_up_in_body_is_world_up_seen_from_the_body(yaw: float, tilt_x: float, tilt_y: float) -> None:
    up = up_in_body(yaw, tilt_x, tilt_y)
    np.testing.assert_allclose(compose_rotation(yaw, tilt_x, tilt_y) @ up, [0, 0, 1], atol=1e-12)
    # the tilt angle is the angle between the body's z and world up, whatever the yaw
    assert math.acos(min(1.0, up[2])) == pytest.approx(
        math.acos(min(1.0, compose_rotation(0.0, tilt_x, tilt_y)[2, 2])), abs=1e-7)


def test_up_in_body_of_a_nose_up_robot_leans_forward() -> None:
    # climbing a ramp along +x (tilt_y < 0, nose up): the body's forward axis points partly up, so
    # world up seen from the body leans forward (+x), by the tilt
    up = up_in_body(0.0, 0.0, -0.1)
    assert up[0] == pytest.approx(math.sin(0.1)) and abs(up[1]) < 1e-12
    np.testing.assert_allclose(up_in_body(1.0), [0, 0, 1], atol=1e-12)


def test_convention_tilt_about_world_x_then_world_y() -> None:
    a, b = 0.2, -0.3
    # Rotation about world x lifts the robot's left (+y) side for positive tilt_x.
    np.testing.assert_allclose(compose_rotation(0, a, 0) @ [0, 1, 0], [0, math.cos(a), math.sin(a)])
    # Negative tilt_y lifts the nose (+x): a robot climbing a ramp that ascends along +x.
    assert (compose_rotation(0, 0, b) @ [1, 0, 0])[2] > 0
    # x first, then y (fixed world axes compose on the left).
    rx = compose_rotation(0, a, 0)
    ry = compose_rotation(0, 0, b)
    np.testing.assert_allclose(compose_rotation(0, a, b), ry @ rx)
    np.testing.assert_allclose(compose_rotation(0.7, a, b), ry @ rx @ compose_rotation(0.7))


_ROBOT_FOR_TILT = _world()


@given(yaw=st.floats(-3.1, 3.1), tilt_x=st.floats(-0.5, 0.5), tilt_y=st.floats(-0.5, 0.5))
@settings(max_examples=30, deadline=None)
def test_robot_tilt_reads_mujoco_orientation(yaw: float, tilt_x: float, tilt_y: float) -> None:
    model, data, robot, _ = _ROBOT_FOR_TILT
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, compose_rotation(yaw, tilt_x, tilt_y).ravel())
    data.qpos[3:7] = quat
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(robot.tilt(), (tilt_x, tilt_y), atol=1e-9)
    assert robot.pose()[2] == pytest.approx(yaw, abs=1e-9)


# ---------------------------------------------------------------------------- build
def test_build_has_the_parts_and_dimensions() -> None:
    model, data, robot, h = _world(cameras=True)
    assert len(h.camera_names) == 5 and all(n.startswith("robot/cam_") for n in h.camera_names)
    for obj, names in ((mujoco.mjtObj.mjOBJ_JOINT, (h.free_joint, *h.wheel_joints)),
                       (mujoco.mjtObj.mjOBJ_ACTUATOR, h.actuators),
                       (mujoco.mjtObj.mjOBJ_BODY, (h.root_body, h.mount_body)),
                       (mujoco.mjtObj.mjOBJ_CAMERA, h.camera_names)):
        for n in names:
            assert mujoco.mj_name2id(model, obj, n) >= 0, n
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, h.root_body)
    assert 3.0 <= model.body_subtreemass[root] <= 4.0
    assert 0.002 <= model.opt.timestep <= 0.005
    robot.set_pose(0.3, -0.2, 1.0)
    pos, rot = robot.camera_pose()
    assert pos[2] == pytest.approx(0.09, abs=0.002)
    np.testing.assert_allclose(pos[:2], [0.3, -0.2], atol=1e-3)
    np.testing.assert_allclose(rot[:, 0], [math.cos(1.0), math.sin(1.0), 0], atol=1e-2)  # x forward
    np.testing.assert_allclose(rot[:, 2], [0, 0, 1], atol=1e-2)                          # z up
    shell = model.geom("robot/shell")
    assert 2 * shell.size[0] == pytest.approx(0.33)


def test_bad_arguments_raise_value_errors() -> None:
    spec = mujoco.MjSpec()
    with pytest.raises(ValueError, match="name"):
        add_robot(spec, name="a/b", cameras=False)
    with pytest.raises(ValueError, match="pose"):
        add_robot(spec, pose=(0, 0), cameras=False)
    add_robot(spec, cameras=False)
    with pytest.raises(ValueError, match="already exists"):
        add_robot(spec, cameras=False)
    _, _, robot, _ = _world()
    with pytest.raises(ValueError, match="v must"):
        robot.drive(float("nan"), 0.0, 1.0)
    with pytest.raises(ValueError, match="duration_s"):
        robot.drive(0.1, 0.0, -1.0)
    with pytest.raises(ValueError, match="n_substeps"):
        robot.step_command(0.1, 0.0, 2.5)
    with pytest.raises(ValueError, match="x, y, yaw"):
        robot.set_pose(0.0, float("inf"), 0.0)


# ---------------------------------------------------------------------------- driving on flat
@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5])
def test_rests_level_on_flat_ground(yaw: float) -> None:
    _, _, robot, _ = _world()
    robot.set_pose(0.5, 0.5, yaw)
    assert max(abs(t) for t in robot.tilt()) < math.radians(0.3)
    assert robot.pose() == pytest.approx((0.5, 0.5, yaw), abs=2e-3)
    assert not robot.in_collision()


def test_drives_straight_and_stays_level() -> None:
    _, _, robot, _ = _world()
    robot.set_pose(0.0, 0.0, 0.5)
    tilts = []
    for _ in range(100):                        # 0.2 m/s for 2 s
        robot.drive(0.2, 0.0, 0.02)
        tilts.append(max(abs(t) for t in robot.tilt()))
    x, y, yaw = robot.pose()
    assert math.hypot(x, y) == pytest.approx(0.4, abs=0.02)
    assert math.atan2(y, x) == pytest.approx(0.5, abs=0.01)
    assert yaw == pytest.approx(0.5, abs=0.01)
    assert max(tilts) < math.radians(0.3)


def test_turns_in_place_and_follows_an_arc() -> None:
    _, _, robot, _ = _world()
    robot.set_pose(0.0, 0.0, 0.0)
    robot.drive(0.0, 1.0, 1.5)
    x, y, yaw = robot.pose()
    assert yaw == pytest.approx(1.5, abs=0.08)
    assert math.hypot(x, y) < 0.01
    # Arc: v = 0.2 m/s, omega = 0.5 rad/s for 2 s against the unicycle model.
    robot.set_pose(0.0, 0.0, 0.0)
    robot.drive(0.2, 0.5, 2.0)
    x, y, yaw = robot.pose()
    r = 0.2 / 0.5
    assert yaw == pytest.approx(1.0, abs=0.06)
    assert x == pytest.approx(r * math.sin(1.0), abs=0.02)
    assert y == pytest.approx(r * (1 - math.cos(1.0)), abs=0.02)


def test_commands_are_clipped_to_the_limits() -> None:
    _, data, robot, _ = _world()
    p = robot.params
    assert robot.wheel_speeds(5.0, 0.0) == robot.wheel_speeds(p.v_max, 0.0)
    assert robot.wheel_speeds(0.0, -9.0) == robot.wheel_speeds(0.0, -p.omega_max)
    left, right = robot.wheel_speeds(0.1, 1.0)
    assert (right - left) * p.wheel_radius / p.wheel_base == pytest.approx(1.0)
    robot.set_pose(0.0, 0.0, 0.0)
    robot.drive(5.0, 0.0, 1.0)
    robot.drive(5.0, 0.0, 1.0)
    assert data.qvel[0] == pytest.approx(p.v_max, abs=0.01)


def test_same_commands_give_bit_identical_trajectories() -> None:
    def run() -> np.ndarray:
        _, data, robot, _ = _ramp_world()
        robot.set_pose(0.0, 0.05, 0.02)
        out = []
        for k in range(120):
            robot.step_command(0.25, 0.3 * math.sin(k / 10), 10)
            out.append(data.qpos.copy())
        return np.array(out)

    assert np.array_equal(run(), run())


_DETERMINISM_SCRIPT = """
import hashlib, math
import mujoco
from sim.world.ground import add_ground_feature
from sim.robot import Robot, add_robot
spec = mujoco.MjSpec()
spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1])
add_ground_feature(spec, "threshold", pos=(0.5, 0.0), height=0.012)
add_ground_feature(spec, "ramp", pos=(1.2, 0.0), angle=math.radians(5.0), length=1.5, width=2.0)
handles = add_robot(spec, cameras=False)
model = spec.compile()
data = mujoco.MjData(model)
robot = Robot(model, data, handles)
robot.set_pose(0.0, 0.05, 0.02)
h = hashlib.sha256()
for k in range(150):
    robot.step_command(0.25, 0.3 * math.sin(k / 10), 10)
    h.update(data.qpos.tobytes())
print(h.hexdigest())
"""


def test_trajectories_are_bit_identical_across_processes() -> None:
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    outs = {subprocess.run([sys.executable, "-c", _DETERMINISM_SCRIPT], cwd=root, check=True,
                           capture_output=True, text=True).stdout.strip() for _ in range(2)}
    assert len(outs) == 1 and len(outs.pop()) == 64


def test_in_collision_with_a_wall_but_not_with_the_ground() -> None:
    _, _, robot, _ = _world(walls=True)
    robot.set_pose(0.0, 0.0, 0.0)
    assert not robot.in_collision()
    hits = []
    for _ in range(60):
        robot.drive(0.3, 0.0, 0.1)
        hits.append(robot.in_collision())
    assert hits[0] is False and any(hits)
    assert robot.pose()[0] < 1.0 - 0.05 - 0.16   # the wall stops it


# ---------------------------------------------------------------------------- ground features
def _drive_over_threshold_and_ramp(robot: Robot, data: mujoco.MjData, on_step=None) -> np.ndarray:
    """Rows: time, x, y, yaw, tilt_x, tilt_y, in_collision, until x passes the ramp's end."""
    robot.set_pose(0.0, 0.0, 0.0)
    rows = []
    while robot.pose()[0] < RAMP_FOOT + RAMP_RUN + 0.2 and data.time < 20.0:
        robot.step_command(0.25, 0.0, 5)
        rows.append((data.time, *robot.pose(), *robot.tilt(), robot.in_collision()))
        if on_step is not None:
            on_step(rows[-1])
    return np.array(rows)


@pytest.mark.parametrize("ramp_deg", [3.0, RAMP_DEG, 8.0])
def test_tilts_on_threshold_and_matches_the_ramp_angle(ramp_deg: float) -> None:
    _, data, robot, _ = _ramp_world(ramp_deg)
    rows = _drive_over_threshold_and_ramp(robot, data)
    x, tilt_x, tilt_y = rows[:, 1], rows[:, 4], rows[:, 5]
    assert x[-1] > RAMP_FOOT + RAMP_RUN, "the robot must climb the whole ramp"
    assert not rows[:, 6].any(), "ground features are not obstacles"
    flat = x < THRESHOLD_X - 0.3
    assert np.abs(tilt_y[flat]).max() < math.radians(0.3)
    near_threshold = (x > THRESHOLD_X - 0.3) & (x < THRESHOLD_X + 0.3)
    # Caster up the bar: nose up (tilt_y < 0); wheels on it: nose down. Both clearly visible.
    assert tilt_y[near_threshold].min() < -math.radians(3)
    assert tilt_y[near_threshold].max() > math.radians(3)
    on_ramp = (x > RAMP_FOOT + 0.2) & (x < RAMP_FOOT + RAMP_RUN - 0.2)  # all contacts on the slope
    assert on_ramp.sum() > 20
    np.testing.assert_allclose(-tilt_y[on_ramp], math.radians(ramp_deg), atol=math.radians(1.0))
    np.testing.assert_allclose(tilt_x[on_ramp], 0.0, atol=math.radians(0.3))


def test_set_pose_on_a_ramp_rests_tilted_across_it() -> None:
    _, _, robot, _ = _ramp_world()
    robot.set_pose(RAMP_FOOT + 0.75, 0.0, math.pi / 2)   # facing +y, the ramp rises to its right
    tilt_x, tilt_y = robot.tilt()
    assert -tilt_y == pytest.approx(math.radians(RAMP_DEG), abs=math.radians(0.5))
    assert tilt_x == pytest.approx(0.0, abs=math.radians(0.5))
    pos, _ = robot.camera_pose()
    assert pos[2] == pytest.approx(0.75 * math.tan(math.radians(RAMP_DEG)) + 0.09, abs=0.01)


# ---------------------------------------------------------------------------- rendered horizon
RING_ELEV = math.radians(30.0)   # the artificial horizon: a bright band above 30 deg world elevation
RING_RADIUS = 10.0
RING_PANELS = 120


def _add_horizon_ring(spec: mujoco.MjSpec) -> None:
    """A mocap ring of thin emissive panels whose lower edge lies at world elevation RING_ELEV as
    seen from the ring's centre (put the centre on the optical centre before rendering). Below it
    only the black background and the dark floor: a sharp, far, parallax-free horizon that stays
    inside the panorama's 0-75 deg rows for any tilt up to ~25 deg."""
    spec.add_material(name="ring_bright", rgba=[1, 1, 1, 1], emission=1.0)
    body = spec.worldbody.add_body(name="horizon_ring", mocap=True)
    z_lo = RING_RADIUS * math.tan(RING_ELEV)
    z_hi = RING_RADIUS * math.tan(RING_ELEV + math.radians(30))
    half_w = RING_RADIUS * math.tan(math.pi / RING_PANELS) * 1.02
    half_t = 0.002   # thin: the panels' bottom faces must not lower the edge
    for k in range(RING_PANELS):
        a = 2 * math.pi * k / RING_PANELS
        body.add_geom(name=f"ring{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[half_t, half_w, (z_hi - z_lo) / 2],
                      pos=[(RING_RADIUS + half_t) * math.cos(a), (RING_RADIUS + half_t) * math.sin(a),
                           (z_lo + z_hi) / 2],
                      quat=[math.cos(a / 2), 0, 0, math.sin(a / 2)], material="ring_bright",
                      contype=0, conaffinity=0)


def _edge_elevations(img: np.ndarray, elevations: np.ndarray) -> np.ndarray:
    """Per column, the elevation (rad) where the column falls from bright to dark below the band."""
    img = img.astype(np.float64)
    thr = 127.5
    out = np.empty(img.shape[1])
    for j in range(img.shape[1]):
        col = img[:, j]
        r1 = int(np.flatnonzero(col > thr).max()) + 1
        a, b = col[r1 - 1], col[r1]
        out[j] = elevations[r1 - 1] + (a - thr) / (a - b) * (elevations[r1] - elevations[r1 - 1])
    return out


def _predicted_edge(rot: np.ndarray, azimuths: np.ndarray) -> np.ndarray:
    """Elevation (rad, robot frame) of the world-elevation-RING_ELEV cone at each column azimuth:
    direction d(e, phi) with n . d = sin(RING_ELEV), n = world up in the robot frame."""
    n = rot.T @ np.array([0.0, 0.0, 1.0])
    a = n[0] * np.cos(azimuths) + n[1] * np.sin(azimuths)
    return np.arcsin(math.sin(RING_ELEV) / np.hypot(a, n[2])) - np.arctan2(a, n[2])


def _horizon_fit(renderer, model, data, robot, fmt) -> dict[str, float]:
    pos, _ = robot.camera_pose()
    data.mocap_pos[0] = pos
    mujoco.mj_forward(model, data)
    img = renderer.render(data, fmt)
    edge = _edge_elevations(img, fmt.elevations)
    yaw = robot.pose()[2]
    rot = compose_rotation(yaw, *robot.tilt())      # the body rotation MuJoCo integrated
    err = edge - _predicted_edge(rot, fmt.azimuths)
    phi = fmt.azimuths
    design = np.stack([np.ones_like(phi), np.cos(phi), np.sin(phi)], axis=1)
    c0, ca, cb = np.linalg.lstsq(design, edge, rcond=None)[0]
    n = rot.T @ np.array([0.0, 0.0, 1.0])
    tau = math.acos(min(1.0, n[2]))                  # tilt magnitude
    # To first order edge = RING_ELEV - tau * cos(phi - atan2(n_y, n_x)): highest at atan2(-n_y, -n_x).
    dphase = math.remainder(math.atan2(cb, ca) - math.atan2(-n[1], -n[0]), 2 * math.pi)
    return {"tau": tau, "amp": math.hypot(ca, cb), "dphase": dphase, "offset": c0 - RING_ELEV,
            "max_err": float(np.abs(err).max()), "rms_err": float(np.sqrt(np.mean(err ** 2)))}


def _horizon_states(face_size: int, fmt) -> list[dict[str, float]]:
    from sim.render.renderer import PanoramaRenderer

    model, data, robot, h = _ramp_world(cameras=True, ring=True)
    fits: list[dict[str, float]] = []
    with PanoramaRenderer(model, list(h.camera_names), face_size=face_size) as renderer:
        robot.set_pose(0.0, 0.0, 0.0)
        fits.append(_horizon_fit(renderer, model, data, robot, fmt))            # flat
        taken = []

        def on_step(row) -> None:                                               # threshold transient
            if not taken and row[1] < RAMP_FOOT and abs(row[5]) > math.radians(4):
                taken.append(_horizon_fit(renderer, model, data, robot, fmt))

        robot.set_pose(0.0, 0.0, 0.0)
        while robot.pose()[0] < RAMP_FOOT + 0.7:
            robot.step_command(0.25, 0.0, 5)
            on_step((data.time, *robot.pose(), *robot.tilt()))
        fits += taken
        robot.stop(0.2)
        fits.append(_horizon_fit(renderer, model, data, robot, fmt))            # on the ramp
        robot.set_pose(RAMP_FOOT + 0.7, -0.3, 0.6)                              # diagonal on it
        fits.append(_horizon_fit(renderer, model, data, robot, fmt))
    assert len(fits) == 4
    return fits


def test_rendered_horizon_follows_the_body_tilt_pano288() -> None:
    from vpr.data.formats import get_format

    fits = _horizon_states(128, get_format("pano288"))
    deg = math.radians(1.0)
    assert fits[0]["tau"] < math.radians(0.3)
    for f in fits[1:]:
        assert f["tau"] > math.radians(4.0)
        assert f["amp"] == pytest.approx(f["tau"], abs=0.15 * deg)          # amplitude = tilt
        assert abs(f["dphase"]) * f["tau"] < 0.1 * deg                       # phase = tilt direction
    for f in fits:
        assert f["max_err"] < 1.0 * deg                                      # every column
        assert f["rms_err"] < 0.5 * deg


def test_rendered_horizon_follows_the_body_tilt_fine() -> None:
    from vpr.data.formats import PanoramaFormat

    fine = PanoramaFormat("fine", 360, 1, np.radians(np.linspace(45.0, 15.0, 241)))
    fits = _horizon_states(512, fine)
    for f in fits:
        assert f["max_err"] < math.radians(0.2)
        assert f["amp"] == pytest.approx(f["tau"], abs=math.radians(0.05))


def test_robot_params_are_validated() -> None:
    from sim.robot import RobotParams

    with pytest.raises(ValueError, match="wheel_radius"):
        RobotParams(wheel_radius=-0.01)
    with pytest.raises(ValueError, match="clearance < shell_top"):
        RobotParams(shell_top=0.1)
    with pytest.raises(ValueError, match="inside radius"):
        RobotParams(caster_offset=0.16)
    assert 3.0 <= RobotParams().mass <= 4.0
