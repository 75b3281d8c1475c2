"""Merge static visual geometry into a few mesh geoms at build time (fewer, lighter draws).

MuJoCo's classic renderer draws every geom with its own display list, and its builtin shapes are
finely cut (a box face into ``numquads x numquads`` quads: 384 vertices; a cylinder ~3600), each
vertex lit by every active light: on llvmpipe a scene of a few hundred boxes is vertex bound at
~40 us per geom per cube face. :func:`batch_visuals` tessellates the primitives (box, sphere,
ellipsoid, cylinder, capsule) into mesh geoms, one per (frame, material, rgba): geoms of static
bodies in world coordinates, geoms of each rigid body that variants move (chairs, cabinet doors,
shutters, curtains, clutter) in that body's frame, so moving the body still moves its mesh.
Material changes (lamp panels, sky, screen emission) apply to the meshes as they share materials.

Lighting is per vertex, so faces with edges longer than :data:`SUBDIV_EDGE`, or than
:data:`SUBDIV_NEAR` times their distance to a light, keep MuJoCo's subdivision and quad diagonals
(the same vertices: the same lighting); small faces get one quad, long thin strips are cut along
their length only; round shapes get about one slice per :data:`CHORD`. 2D textures get the texture
coordinates of MuJoCo's builtin display lists (the renderer scales them by ``texrepeat`` for meshes
too). Renders match the unmerged scene to a fraction of a grey level on average.

The merged meshes are visual only (``contype = conaffinity = 0``, no mass) in geom group
:data:`BATCH_GROUP`; the original primitives stay in the model (collisions, ray casts, physics,
segmentation) and move to group :data:`ORIGINAL_GROUP`, which colour renders hide. Geoms that are
transparent, not a primitive or already outside group 0 stay as they are. Ray casts
(``mj_ray``) with ``geomgroup=None`` also hit the meshes: pass a group mask without group 2.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import lru_cache

import mujoco
import numpy as np

BATCH_GROUP = 2
ORIGINAL_GROUP = 3
BATCH_PREFIX = "batch_"
SUBDIV_EDGE = 1.0  # m: box edges longer than this keep MuJoCo's subdivision (lighting is per vertex)
SUBDIV_NEAR = 0.4  # ... and edges longer than this fraction of the distance to the nearest light
SUBDIV_WIDTH = 0.1  # m: faces narrower than this are strips: they cover few pixels
CHORD = 0.1  # m: azimuth step of round shapes (MuJoCo's numslices at most, 6 at least)
STRIP_EDGE = 1.5  # m: strips (faces narrower than SUBDIV_WIDTH) subdivide along edges longer than this

G = mujoco.mjtGeom
MERGEABLE = tuple(int(t) for t in (G.mjGEOM_BOX, G.mjGEOM_SPHERE, G.mjGEOM_ELLIPSOID, G.mjGEOM_CYLINDER,
                                    G.mjGEOM_CAPSULE))


@dataclass
class Part:
    """Triangles of one tessellated primitive in its local frame: positions, unit normals, faces
    and the texture coordinates MuJoCo's builtin display list gives the same surface points."""

    vert: np.ndarray
    normal: np.ndarray
    face: np.ndarray
    uv: np.ndarray


@dataclass
class BatchInfo:
    """What :func:`batch_visuals` did: merged mesh geom names and how many primitives they hold."""

    meshes: list[str] = field(default_factory=list)
    merged: int = 0


def _quads(rows: int, cols: int, diagonal: int = 1) -> np.ndarray:
    """Two triangles per cell of a rows x cols vertex grid (row-major), split along the diagonal
    from corner (0, 1) to (1, 0) of the cell (``diagonal=1``) or from (0, 0) to (1, 1) (``0``).

    Per-vertex (Gouraud) lighting depends on the split: Mesa cuts a ``GL_QUADS`` quad v0..v3 into
    (v0 v1 v3), (v1 v2 v3), and the splits here follow MuJoCo's builtin quads."""
    idx = np.arange(rows * cols).reshape(rows, cols)
    q0, q1, q2, q3 = idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]
    tris = ((q0, q1, q3), (q1, q2, q3)) if diagonal else ((q0, q1, q2), (q0, q2, q3))
    return np.stack([np.stack(t, -1) for t in tris], 2).reshape(-1, 3)


def _box_faces() -> list[tuple[int, float, int, int, int, int, int]]:
    """Per box face: normal axis k and sign, texture axes (P, Q), grid columns / rows axes (a, b)
    with a x b along the outward normal, and the quad diagonal of MuJoCo's list (+z, +x and -y
    faces split from (P1, Q0) to (P0, Q1), the others the other way)."""
    out = []
    for k, (p, q) in ((2, (0, 1)), (0, (1, 2)), (1, (0, 2))):
        for sign in (1.0, -1.0):
            a, b = (p, q) if np.cross(np.eye(3)[p], np.eye(3)[q])[k] * sign > 0 else (q, p)
            out.append((k, sign, p, q, a, b, int((sign > 0) == (k != 1))))
    return out


_BOX_FACES = _box_faces()


@lru_cache(maxsize=256)
def _unit_face(f: int, na: int, nb: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Face ``f`` of the unit box as an na x nb grid: vertices, normals, triangles, uv (cached)."""
    k, sign, p, q, a, b, diagonal = _BOX_FACES[f]
    ua, ub = np.meshgrid(np.linspace(-1, 1, na + 1), np.linspace(-1, 1, nb + 1))
    unit = np.zeros((nb + 1, na + 1, 3))
    unit[..., k], unit[..., a], unit[..., b] = sign, ua, ub
    unit = unit.reshape(-1, 3)
    normal = np.zeros_like(unit)
    normal[:, k] = sign
    uv = np.stack([(unit[:, p] + 1) / 2, (1 - unit[:, q]) / 2], -1)
    return unit, normal, _quads(nb + 1, na + 1, diagonal), uv


def box_part(half: np.ndarray, numquads: int, edge: float = SUBDIV_EDGE) -> Part:
    """Box of half sizes ``half``: per face a grid of ``numquads`` cells (MuJoCo's, so the same
    vertices and per-vertex lighting) along edges longer than ``edge`` (:data:`STRIP_EDGE` on
    strips narrower than :data:`SUBDIV_WIDTH`), else one cell (flat normals: vertices are per face).

    Texture coordinates as in MuJoCo's box list: u = (P + 1) / 2, v = (1 - Q) / 2 in unit
    coordinates, (P, Q) = (x, y) on the z faces, (y, z) on the x faces, (x, z) on the y faces."""
    parts = []
    for f, (*_, a, b, _) in enumerate(_BOX_FACES):
        limit = edge if 2 * min(half[a], half[b]) > SUBDIV_WIDTH else STRIP_EDGE
        na, nb = (numquads if 2 * half[i] > limit else 1 for i in (a, b))
        unit, normal, face, uv = _unit_face(f, na, nb)
        parts.append(Part(unit * half, normal, face, uv))
    return _concat(parts)


def _surface(pos: np.ndarray, normal: np.ndarray, uv: np.ndarray) -> Part:
    """A rows x cols grid surface (row = along the axis, column = azimuth, seam duplicated)."""
    rows, cols = pos.shape[:2]
    face = _quads(rows, cols)
    vert = pos.reshape(-1, 3)
    e = vert[face]
    area = np.linalg.norm(np.cross(e[:, 1] - e[:, 0], e[:, 2] - e[:, 0]), axis=1)
    return Part(vert, normal.reshape(-1, 3), face[area > 1e-12], uv.reshape(-1, 2))


def _resolution(radius: float, vis: mujoco.MjVisual) -> tuple[int, int]:
    """(slices, stacks) of a round shape: about one :data:`CHORD` per slice, within MuJoCo's."""
    slices, stacks = int(vis.quality.numslices), int(vis.quality.numstacks)
    n = int(np.clip(np.ceil(2 * np.pi * radius / CHORD), 6, max(slices, 6)))
    return n, int(np.clip(n // 2 if n < slices else stacks, 3, max(stacks, 3)))


def _azimuth(slices: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """cos, sin (seam closed exactly) and u = az / 2 pi of ``slices + 1`` azimuth columns."""
    az = 2 * np.pi * np.arange(slices + 1) / slices
    c, s = np.cos(az), np.sin(az)
    c[-1], s[-1] = 1.0, 0.0
    return c, s, np.arange(slices + 1) / slices


def sphere_part(size: np.ndarray, vis: mujoco.MjVisual, half_length: float = 0.0) -> Part:
    """Ellipsoid with semi-axes ``size`` (a sphere when equal); with ``half_length`` > 0 a capsule
    of radius ``size[0]`` whose hemispheres sit at z = +-half_length, joined by the open cylinder.
    Texture v as in MuJoCo: 0.5 - el / pi on spheres; per part (hemispheres, side) on capsules."""
    slices, stacks = _resolution(float(max(size)), vis)
    stacks += stacks % 2
    c, s, u = _azimuth(slices)
    el = np.linspace(-np.pi / 2, np.pi / 2, stacks + 1)
    if half_length <= 0:
        rows = [(el, np.zeros_like(el), 0.5 - el / np.pi)]
    else:
        lo, hi = el[: stacks // 2 + 1], el[stacks // 2:]
        rows = [(lo, np.full_like(lo, -half_length), -2 * lo / np.pi),
                (np.zeros(2), np.array([-half_length, half_length]), np.array([1.0, 0.0])),
                (hi, np.full_like(hi, half_length), 1 - 2 * hi / np.pi)]
    parts = []
    for e, shift, v in rows:
        ce, se = np.cos(e)[:, None], np.sin(e)[:, None]
        unit = np.stack([ce * c, ce * s, se * np.ones_like(c)], -1)
        pos = unit * size
        pos[..., 2] += shift[:, None]
        n = unit / size
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        uu = np.broadcast_to(u, ce.shape[:1] + u.shape).copy()
        pole = np.abs(np.abs(e) - np.pi / 2) < 1e-9  # pole vertices: u in the middle of the slice
        uu[pole & (e < 0)] += 0.5 / slices
        uu[pole & (e > 0)] -= 0.5 / slices
        uv = np.stack([uu, np.broadcast_to(v[:, None], uu.shape)], -1)
        parts.append(_surface(pos, n, uv))
    return _concat(parts)


def cylinder_part(radius: float, half_length: float, vis: mujoco.MjVisual,
                  edge: float = SUBDIV_EDGE) -> Part:
    """Closed cylinder along z: side and two cap disks, subdivided like MuJoCo's when longer
    (wider) than ``edge``, else one cell.
    Texture coordinates as in MuJoCo: side (az / 2 pi, (1 - z) / 2), caps (0.5 + 0.5 x, 0.5 + 0.5 y)
    in unit coordinates."""
    slices, stacks = _resolution(radius, vis)
    nz = int(vis.quality.numstacks) if 2 * half_length > edge and 2 * radius > SUBDIV_WIDTH else 1
    rings = max(1, int(vis.quality.numstacks) // 2) if 2 * radius > edge else 1
    c, s, u = _azimuth(slices)
    h = np.linspace(-1.0, 1.0, nz + 1)[:, None]
    one = np.ones_like(h)
    pos = np.stack([radius * c * one, radius * s * one, half_length * h * np.ones_like(c)], -1)
    n = np.stack([c * one, s * one, 0 * pos[..., 2]], -1)
    uv = np.stack([u * one, (1 - h) / 2 * np.ones_like(c)], -1)
    parts = [_surface(pos, n, uv)]
    r = np.linspace(0.0, 1.0, rings + 1)[:, None]
    for sign in (-1.0, 1.0):
        cc, ss = (c, s) if sign < 0 else (c[::-1], s[::-1])  # rows run outwards: flip for the top
        x, y = r * cc, r * ss
        pos = np.stack([radius * x, radius * y, np.full_like(x, sign * half_length)], -1)
        n = np.zeros_like(pos)
        n[..., 2] = sign
        parts.append(_surface(pos, n, np.stack([0.5 + 0.5 * x, 0.5 + 0.5 * y], -1)))
    return _concat(parts)


def _concat(parts: list[Part]) -> Part:
    out_f, base = [], 0
    for p in parts:
        out_f.append(p.face + base)
        base += len(p.vert)
    return Part(np.concatenate([p.vert for p in parts]), np.concatenate([p.normal for p in parts]),
                np.concatenate(out_f), np.concatenate([p.uv for p in parts]))


def primitive_part(gtype: int, size: np.ndarray, vis: mujoco.MjVisual,
                   edge: float = SUBDIV_EDGE) -> tuple[Part, np.ndarray]:
    """Tessellate a primitive of compiled ``geom_size`` (flat faces subdivided along edges longer
    than ``edge``); also return its visual size (what the renderer scales the unit display list
    by, the reference of uniform texture repeats)."""
    if gtype == int(G.mjGEOM_BOX):
        return box_part(size, int(vis.quality.numquads), edge), size.copy()
    if gtype == int(G.mjGEOM_SPHERE):
        r = np.full(3, size[0])
        return sphere_part(r, vis), r
    if gtype == int(G.mjGEOM_ELLIPSOID):
        return sphere_part(size, vis), size.copy()
    if gtype == int(G.mjGEOM_CYLINDER):
        return cylinder_part(float(size[0]), float(size[1]), vis, edge), np.array([size[0], size[0], size[1]])
    if gtype == int(G.mjGEOM_CAPSULE):
        part = sphere_part(np.full(3, size[0]), vis, half_length=float(size[1]))
        return part, np.array([size[0], size[0], size[1]])
    raise ValueError(f"geom type {gtype} is not a mergeable primitive")


def texcoords(uv: np.ndarray, ref: np.ndarray, uniform: bool) -> np.ndarray:
    """Texture coordinates of display-list ``uv`` before the renderer's texture matrix, whose
    ``texrepeat`` scale a mesh shares with the primitive; a uniform repeat also scales by the
    visual size, ``ref`` here (the mesh's own size is divided out once it is compiled)."""
    return uv * ref[:2] if uniform else uv


def _body_chain(model: mujoco.MjModel, b: int) -> list[int]:
    chain = [b]
    while chain[-1] != 0:
        chain.append(int(model.body_parentid[chain[-1]]))
    return chain


def _frame_of(model: mujoco.MjModel, b: int, eligible: set[str], movable: set[str]) -> int | None:
    """Body whose frame the geoms of body ``b`` merge in: 0 (world) for static bodies, ``b`` for a
    movable rigid body, None when its geoms must stay as they are."""
    chain = _body_chain(model, b)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, i) or "" for i in chain]
    if b != 0 and names[0] not in eligible:
        return None
    for i in chain:
        if i != 0 and (model.body_jntnum[i] > 0 or model.body_mocapid[i] >= 0):
            return None
    if names[0] in movable:
        return b
    if any(n in movable for n in names[1:]):
        return None
    return 0


def _material_alpha(model: mujoco.MjModel, g: int) -> float:
    mat = int(model.geom_matid[g])
    return float(model.mat_rgba[mat, 3]) if mat >= 0 else float(model.geom_rgba[g, 3])


def batch_visuals(spec: mujoco.MjSpec, eligible: Iterable[str], movable: Iterable[str]) -> BatchInfo:
    """Add merged visual meshes to ``spec`` (not yet compiled) and move the merged primitives to
    :data:`ORIGINAL_GROUP`.

    Args:
        spec: the finished world; compiled once here to read the geoms' poses and sizes.
        eligible: names of the bodies whose geoms may merge (others stay untouched).
        movable: eligible rigid bodies that variants move (merged in their own frame).
    """
    eligible, movable = set(eligible), set(movable)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    groups: dict[tuple, list[int]] = {}
    for g in range(model.ngeom):
        if (int(model.geom_type[g]) not in MERGEABLE or model.geom_group[g] != 0
                or _material_alpha(model, g) < 1.0 or model.geom_rgba[g, 3] < 1.0):
            continue
        frame = _frame_of(model, int(model.geom_bodyid[g]), eligible, movable)
        if frame is None:
            continue
        key = (frame, int(model.geom_matid[g]), *np.round(model.geom_rgba[g], 6).tolist())
        groups.setdefault(key, []).append(g)
    info = BatchInfo()
    geoms = {int(e.id): e for e in spec.geoms}  # compiled id -> spec element
    uniform_uv: dict[str, np.ndarray] = {}
    for (frame, mat, *_), members in groups.items():
        name = f"{BATCH_PREFIX}{len(info.meshes)}"
        uv = _add_mesh(spec, model, data, name, frame, mat, members)
        if uv is not None:
            uniform_uv[name] = uv
        for g in members:
            geoms[g].group = ORIGINAL_GROUP
        info.meshes.append(name)
        info.merged += len(members)
    if uniform_uv:  # divide out the mesh geoms' sizes, known once compiled
        sized = spec.compile()
        for name, uv in uniform_uv.items():
            size = sized.geom_size[mujoco.mj_name2id(sized, mujoco.mjtObj.mjOBJ_GEOM, name), :2]
            spec.mesh(name).usertexcoord = (uv / np.maximum(size, mujoco.mjMINVAL)).ravel().tolist()
    return info


def _edge_limit(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> float:
    """Longest unsubdivided edge for geom ``g``: :data:`SUBDIV_EDGE`, less near a positional light
    (lighting varies faster there), judged from the geom's bounding sphere in the built pose."""
    pos = data.light_xpos[model.light_type != mujoco.mjtLightType.mjLIGHT_DIRECTIONAL]
    if not len(pos):
        return SUBDIV_EDGE
    gap = np.linalg.norm(pos - data.geom_xpos[g], axis=1).min() - model.geom_rbound[g]
    return float(min(SUBDIV_EDGE, SUBDIV_NEAR * max(gap, 0.0)))


def _add_mesh(spec: mujoco.MjSpec, model: mujoco.MjModel, data: mujoco.MjData, name: str,
              frame: int, mat: int, members: list[int]) -> np.ndarray | None:
    """Add mesh + geom ``name`` for ``members``; return the texture coordinates still to be
    divided by the compiled mesh geom's size (uniform texture repeat), else None."""
    tex = int(model.mat_texid[mat, mujoco.mjtTextureRole.mjTEXROLE_RGB]) if mat >= 0 else -1
    textured = tex >= 0 and model.tex_type[tex] == mujoco.mjtTexture.mjTEXTURE_2D
    uniform = bool(model.mat_texuniform[mat]) if mat >= 0 else False
    verts, normals, faces, uvs, base = [], [], [], [], 0
    for g in members:
        part, ref = primitive_part(int(model.geom_type[g]), model.geom_size[g].copy(), model.vis,
                                   _edge_limit(model, data, g))
        if frame == 0:
            rot, pos = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g]
        else:
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, model.geom_quat[g])
            rot, pos = rot.reshape(3, 3), model.geom_pos[g]
        verts.append(part.vert @ rot.T + pos)
        normals.append(part.normal @ rot.T)
        faces.append(part.face + base)
        base += len(part.vert)
        if textured:
            uvs.append(texcoords(part.uv, ref, uniform))
    mesh = spec.add_mesh(name=name)
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
    mesh.uservert = np.concatenate(verts).ravel().tolist()
    mesh.usernormal = np.concatenate(normals).ravel().tolist()
    mesh.userface = np.concatenate(faces).ravel().tolist()
    if textured:
        mesh.usertexcoord = np.concatenate(uvs).ravel().tolist()
    body = spec.worldbody
    if frame != 0:
        body = spec.body(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, frame))
    geom = body.add_geom(type=G.mjGEOM_MESH, meshname=name, name=name, contype=0, conaffinity=0,
                         group=BATCH_GROUP, density=0.0, rgba=[*map(float, model.geom_rgba[members[0]])])
    if mat >= 0:
        geom.material = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_MATERIAL, mat)
    return np.concatenate(uvs) if textured and uniform else None
