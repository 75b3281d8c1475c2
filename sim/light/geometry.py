"""World-space surfaces of the merged static meshes at the model's current body poses.

Reads the compiled model (meshes, materials, textures) and ``data`` (geom poses after
``mj_kinematics``) and returns what the transport needs: triangles for ray casting and per texel
of the atlas layout a position, a unit shading normal, the diffuse albedo (material colour times
its texture at the texel, as the classic renderer shows it) and the material name.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.light.atlas import KIND_TRI, Layout


@dataclass
class Surfaces:
    """``tris`` float32 ``[T, 3, 3]`` world triangles (global order of the layout); ``tri_mesh``
    int32 ``[T]``; per texel ``pos``/``normal`` float64 ``[N, 3]`` (m, unit), ``albedo`` float64
    ``[N, 3]`` in [0, 1], ``texel_mesh`` int32 ``[N]``; ``mesh_material[k]`` the material name of
    mesh ``k`` (or None)."""

    tris: np.ndarray
    tri_mesh: np.ndarray
    pos: np.ndarray
    normal: np.ndarray
    albedo: np.ndarray
    texel_mesh: np.ndarray
    mesh_material: list[str | None]


def _frame(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> tuple[np.ndarray, np.ndarray]:
    """(A, b) with ``world = p @ A + b`` for points ``p`` in the user frame of mesh geom ``g``."""
    mid = int(model.geom_dataid[g])
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, model.mesh_quat[mid])
    a = r.reshape(3, 3) @ data.geom_xmat[g].reshape(3, 3).T
    return a, data.geom_xpos[g] - model.mesh_pos[mid] @ a


def _interp(values: np.ndarray, st: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Bilinear (quads) or barycentric (triangles) interpolation of corner ``values`` [N, 4, k]."""
    s, t = st[:, :1], st[:, 1:]
    quad = (1 - s) * (1 - t) * values[:, 0] + s * (1 - t) * values[:, 1] + (1 - s) * t * values[:, 2] \
        + s * t * values[:, 3]
    bary = (1 - s - t) * values[:, 0] + s * values[:, 1] + t * values[:, 2]
    return np.where(tri[:, None], bary, quad)


def _albedo(model: mujoco.MjModel, lay: Layout, texel_mesh: np.ndarray, uv: np.ndarray,
            geom_ids: list[int]) -> np.ndarray:
    out = np.zeros((lay.ntexel, 3))
    for k, name in enumerate(lay.mesh_material):
        sel = texel_mesh == k
        if not sel.any():
            continue
        mat = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, name) if name else -1
        rgba = model.mat_rgba[mat] if mat >= 0 else lay.mesh_rgba[k]
        if not ((rgba[:3] >= 0) & (rgba[:3] <= 1)).all():
            raise ValueError(
                f"albedo of mesh {lay.mesh_names[k]!r} (material {name!r}) is outside [0, 1]: rgba "
                f"{np.round(rgba, 4).tolist()}; material and geom colours must lie in [0, 1]"
            )
        colour = np.broadcast_to(np.asarray(rgba[:3], dtype=np.float64), (int(sel.sum()), 3)).copy()
        tex = int(model.mat_texid[mat, mujoco.mjtTextureRole.mjTEXROLE_RGB]) if mat >= 0 else -1
        if tex >= 0 and model.tex_type[tex] == mujoco.mjtTexture.mjTEXTURE_2D:
            w, h, c = int(model.tex_width[tex]), int(model.tex_height[tex]), int(model.tex_nchannel[tex])
            adr = int(model.tex_adr[tex])
            img = model.tex_data[adr: adr + w * h * c].reshape(h, w, c)[..., :3].astype(np.float64) / 255.0
            scale = np.asarray(model.mat_texrepeat[mat], dtype=np.float64)
            if model.mat_texuniform[mat]:
                scale = scale * model.geom_size[geom_ids[k], :2]
            tc = uv[sel] * scale
            col = np.floor((tc[:, 0] % 1.0) * w).astype(np.int64).clip(0, w - 1)
            row = np.floor((tc[:, 1] % 1.0) * h).astype(np.int64).clip(0, h - 1)
            colour *= img[row, col]
        out[sel] = colour
    bad = (out < 0) | (out > 1) | ~np.isfinite(out)
    if bad.any():
        k = int(texel_mesh[np.flatnonzero(bad.any(axis=1))[0]])
        raise ValueError(
            f"albedo of mesh {lay.mesh_names[k]!r} (material {lay.mesh_material[k]!r}) is outside [0, 1]: "
            f"{out[bad.any(axis=1)][0].tolist()}; material and geom colours must lie in [0, 1]"
        )
    return out


def extract_surfaces(model: mujoco.MjModel, data: mujoco.MjData, lay: Layout) -> Surfaces:
    """Surfaces of the layout's meshes at the poses in ``data`` (run ``mj_kinematics`` first)."""
    geom_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in lay.mesh_names]
    if min(geom_ids) < 0:
        raise ValueError("the model lacks mesh geoms of the atlas layout (built with another layout?)")
    tris, tri_mesh = [], []
    frames = []
    for k, g in enumerate(geom_ids):
        mid = int(model.geom_dataid[g])
        f0, f1 = lay.mesh_tris[k]
        if int(model.mesh_facenum[mid]) != f1 - f0:
            raise ValueError(f"mesh {lay.mesh_names[k]!r}: compiled face count differs from the layout's")
        va, vn = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        fa = int(model.mesh_faceadr[mid])
        vert = model.mesh_vert[va: va + vn].astype(np.float64)
        face = model.mesh_face[fa: fa + (f1 - f0)]
        world = vert @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        tris.append(world[face])
        tri_mesh.append(np.full(f1 - f0, k, dtype=np.int32))
        frames.append(_frame(model, data, g))
    chart = lay.texel_chart
    texel_mesh = lay.mesh[chart]
    st = lay.texel_st
    local = lay.corner[chart] + st[:, :1] * lay.e1[chart] + st[:, 1:] * lay.e2[chart]
    tri = lay.kind[chart] == KIND_TRI
    nrm = _interp(lay.normals[chart], st, tri)
    uv = _interp(lay.uv[chart], st, tri)
    a_all = np.stack([f[0] for f in frames])[texel_mesh]
    b_all = np.stack([f[1] for f in frames])[texel_mesh]
    pos = np.einsum("ni,nij->nj", local, a_all) + b_all
    normal = np.einsum("ni,nij->nj", nrm, a_all)
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    if (length < 1e-9).any():
        raise ValueError("a merged mesh has a zero normal: cannot light it")
    return Surfaces(
        tris=np.concatenate(tris).astype(np.float32), tri_mesh=np.concatenate(tri_mesh),
        pos=pos, normal=normal / length, albedo=_albedo(model, lay, texel_mesh, uv, geom_ids),
        texel_mesh=texel_mesh.astype(np.int32), mesh_material=lay.mesh_material,
    )
