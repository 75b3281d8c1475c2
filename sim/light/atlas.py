"""Light-map atlas layout: one chart per quad or triangle of the merged static meshes.

Every parallelogram quad of a merged mesh (two consecutive triangles sharing an edge, as
:mod:`sim.world.batching` emits them) gets a rectangular chart of ``nu x nv`` texels, every other
triangle a chart whose lower-left half it covers, and triangles smaller than half a texel one
texel. Corner texture coordinates land on the centres of the chart's outer texels, so bilinear
filtering never reads a neighbouring chart (no gutters needed). Texel ``(i, j)`` of a chart holds
the radiance at chart parameter ``s = (i + 0.5) / nu``, ``t = (j + 0.5) / nv`` (``s + t <= 1``
folded back on triangle charts): ``p = origin + s * e1 + t * e2`` in the mesh's frame.

The layout depends only on the meshes' shapes in their own frames, so one layout serves every
variant (moved chairs keep their charts); only the atlas pixels change per variant.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

ATLAS_TEXTURE = "bake_atlas"
ATLAS_MATERIAL = "bake_atlas"
DYNAMIC_MATERIAL = "bake_dynamic"  # emission-only, untextured: dynamic geoms show their geom rgba
MAX_CHART = 256  # texels along one chart edge
KIND_QUAD, KIND_TRI, KIND_POINT = 0, 1, 2


@dataclass
class Layout:
    """Charts and texels of the atlas (all arrays indexed as documented; lengths in metres).

    Per mesh ``k``: ``mesh_names[k]`` (= its geom's name), ``mesh_tris[k]`` = (first, end) global
    triangle range, ``mesh_material[k]`` / ``mesh_rgba[k]`` its geom's own material and rgba.
    Per triangle: ``tri_chart`` int32 chart, ``tri_st`` float32 ``[T, 3, 2]`` chart parameters of
    its corners. Per chart: ``origin`` int32 ``[C, 2]`` (x, y) texel of the chart's corner,
    ``size`` int32 ``[C, 2]`` (nu, nv), ``kind`` int8, ``mesh`` int32, ``corner`` float64
    ``[C, 3]`` and ``e1``, ``e2`` ``[C, 3]`` in the mesh frame, ``normals`` ``[C, 4, 3]`` (at
    s, t = (0, 0), (1, 0), (0, 1), (1, 1)) and ``uv`` ``[C, 4, 2]`` material texture coordinates
    there. Per texel: ``texel_chart`` int32, ``texel_st`` float64 ``[N, 2]``, ``texel_xy`` int32
    ``[N, 2]``. ``width``, ``height``: atlas size in texels; ``texel``: nominal texel edge (m).
    """

    width: int
    height: int
    texel: float
    mesh_names: list[str]
    mesh_tris: list[tuple[int, int]]
    mesh_material: list[str | None]
    mesh_rgba: np.ndarray
    tri_chart: np.ndarray
    tri_st: np.ndarray
    origin: np.ndarray
    size: np.ndarray
    kind: np.ndarray
    mesh: np.ndarray
    corner: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    texel_chart: np.ndarray
    texel_st: np.ndarray
    texel_xy: np.ndarray

    @property
    def ntexel(self) -> int:
        return len(self.texel_chart)

    def texel_of(self, tri: np.ndarray, bu: np.ndarray, bv: np.ndarray) -> np.ndarray:
        """Flat atlas index (``y * width + x``) of the texel at barycentric (``bu``, ``bv``) of
        global triangles ``tri`` (Embree's convention: ``p = (1-u-v) v0 + u v1 + v v2``)."""
        st = self.tri_st[tri]
        w0 = 1.0 - bu - bv
        s = w0 * st[:, 0, 0] + bu * st[:, 1, 0] + bv * st[:, 2, 0]
        t = w0 * st[:, 0, 1] + bu * st[:, 1, 1] + bv * st[:, 2, 1]
        c = self.tri_chart[tri]
        n = self.size[c]
        i = np.clip((s * n[:, 0]).astype(np.int64), 0, n[:, 0] - 1)
        j = np.clip((t * n[:, 1]).astype(np.int64), 0, n[:, 1] - 1)
        x, y = self.origin[c, 0] + i, self.origin[c, 1] + j
        return y * self.width + x


def _charts_of_mesh(vert: np.ndarray, face: np.ndarray, normal: np.ndarray, uv: np.ndarray,
                    texel: float) -> tuple[list, np.ndarray, np.ndarray]:
    """Charts (kind, corner, e1, e2, normals[4], uv[4], nu, nv) and per-triangle (chart, st[3,2])."""
    charts: list[tuple] = []
    tri_chart = np.zeros(len(face), dtype=np.int64)
    tri_st = np.zeros((len(face), 3, 2))
    k = 0
    while k < len(face):
        a = face[k]
        done = False
        if k + 1 < len(face):
            b = face[k + 1]
            shared = [v for v in a if v in b]
            if len(shared) == 2:
                x = next(v for v in a if v not in shared)
                y = next(v for v in b if v not in shared)
                s1, s2 = shared
                p = vert
                if np.allclose(p[x] + p[y], p[s1] + p[s2], atol=1e-7):
                    idx = [x, s1, s2, y]
                    st = {x: (0.0, 0.0), s1: (1.0, 0.0), s2: (0.0, 1.0), y: (1.0, 1.0)}
                    charts.append((KIND_QUAD, p[x], p[s1] - p[x], p[s2] - p[x], normal[idx], uv[idx]))
                    for kk, f in ((k, a), (k + 1, b)):
                        tri_chart[kk] = len(charts) - 1
                        tri_st[kk] = [st[v] for v in f]
                    k += 2
                    done = True
        if not done:
            idx = [a[0], a[1], a[2], a[2]]
            charts.append((KIND_TRI, vert[a[0]], vert[a[1]] - vert[a[0]], vert[a[2]] - vert[a[0]],
                           normal[idx], uv[idx]))
            tri_chart[k] = len(charts) - 1
            tri_st[k] = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]
            k += 1
    out = []
    for kind, o, e1, e2, nrm, tuv in charts:
        l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
        if max(l1, l2) < 0.5 * texel:
            nu = nv = 1
            kind = KIND_POINT
        else:
            nu = int(np.clip(np.ceil(l1 / texel) + 1, 2, MAX_CHART))
            nv = int(np.clip(np.ceil(l2 / texel) + 1, 2, MAX_CHART))
        out.append((kind, o, e1, e2, nrm, tuv, nu, nv))
    return out, tri_chart, tri_st


def _pack(sizes: np.ndarray, width: int) -> tuple[np.ndarray, int]:
    """Shelf packing of charts ``sizes`` [C, 2] (nu, nv) into rows of ``width``: origins, height."""
    origin = np.zeros_like(sizes)
    order = np.lexsort((np.arange(len(sizes)), -sizes[:, 1]))  # tallest first, stable
    x = y = shelf = 0
    for c in order:
        nu, nv = int(sizes[c, 0]), int(sizes[c, 1])
        if x + nu > width:
            x, y, shelf = 0, y + shelf, 0
        origin[c] = (x, y)
        x += nu
        shelf = max(shelf, nv)
    return origin, y + shelf


def layout_atlas(spec: mujoco.MjSpec, mesh_names: list[str], texel: float) -> Layout:
    """Lay out charts for the merged meshes ``mesh_names`` of ``spec`` (not yet compiled) at
    ``texel`` metres per texel, and give each mesh per-corner atlas texture coordinates
    (``usertexcoord`` + ``userfacetexcoord``). The meshes' own texture coordinates are kept in the
    layout (``uv``) for the albedo; call :func:`use_atlas_material` to show the atlas."""
    if not texel > 0:
        raise ValueError(f"texel must be > 0 m, got {texel}")
    all_charts: list[tuple] = []
    tri_chart, tri_st, mesh_tris, chart_mesh = [], [], [], []
    materials: list[str | None] = []
    rgba: list[list[float]] = []
    base = 0
    for m, name in enumerate(mesh_names):
        mesh = spec.mesh(name)
        vert = np.asarray(mesh.uservert, dtype=np.float64).reshape(-1, 3)
        face = np.asarray(mesh.userface, dtype=np.int64).reshape(-1, 3)
        normal = np.asarray(mesh.usernormal, dtype=np.float64).reshape(-1, 3)
        if normal.shape != vert.shape:
            raise ValueError(f"mesh {name!r}: expected one normal per vertex")
        tc = np.asarray(mesh.usertexcoord, dtype=np.float64).reshape(-1, 2)
        uv = tc if len(tc) == len(vert) else np.zeros((len(vert), 2))
        charts, tc_idx, st = _charts_of_mesh(vert, face, normal, uv, texel)
        tri_chart.append(tc_idx + len(all_charts))
        geom = spec.geom(name)
        materials.append(geom.material or None)
        rgba.append(list(geom.rgba))
        tri_st.append(st)
        all_charts.extend(charts)
        chart_mesh.extend([m] * len(charts))
        mesh_tris.append((base, base + len(face)))
        base += len(face)
    sizes = np.array([(c[6], c[7]) for c in all_charts], dtype=np.int64)
    total = int((sizes[:, 0] * sizes[:, 1]).sum())
    width = int(min(4096, max(256, 2 ** int(np.ceil(np.log2(np.sqrt(total * 1.3)))))))
    if sizes[:, 0].max() > width:
        raise ValueError(f"a chart of {sizes[:, 0].max()} texels does not fit the atlas width {width}")
    origin, height = _pack(sizes, width)
    height = int(np.ceil(height / 4) * 4)
    lay = Layout(
        width=width, height=height, texel=float(texel), mesh_names=list(mesh_names), mesh_tris=mesh_tris,
        mesh_material=materials, mesh_rgba=np.array(rgba),
        tri_chart=np.concatenate(tri_chart).astype(np.int32),
        tri_st=np.concatenate(tri_st).astype(np.float32),
        origin=origin.astype(np.int32), size=sizes.astype(np.int32),
        kind=np.array([c[0] for c in all_charts], dtype=np.int8), mesh=np.array(chart_mesh, dtype=np.int32),
        corner=np.array([c[1] for c in all_charts]), e1=np.array([c[2] for c in all_charts]),
        e2=np.array([c[3] for c in all_charts]), normals=np.array([c[4] for c in all_charts]),
        uv=np.array([c[5] for c in all_charts]),
        texel_chart=np.zeros(0, np.int32), texel_st=np.zeros((0, 2)), texel_xy=np.zeros((0, 2), np.int32),
    )
    _texels(lay)
    _write_texcoords(spec, lay)
    return lay


def _texels(lay: Layout) -> None:
    """Fill the per-texel arrays (chart, parameters, atlas position) of ``lay``."""
    nu, nv = lay.size[:, 0].astype(np.int64), lay.size[:, 1].astype(np.int64)
    count = nu * nv
    chart = np.repeat(np.arange(len(count)), count)
    k = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    i, j = k % nu[chart], k // nu[chart]
    s = (i + 0.5) / nu[chart]
    t = (j + 0.5) / nv[chart]
    tri = lay.kind[chart] == KIND_TRI
    over = tri & (s + t > 1.0)
    tot = s + t
    s = np.where(over, s / tot, s)
    t = np.where(over, t / tot, t)
    lay.texel_chart = chart.astype(np.int32)
    lay.texel_st = np.stack([s, t], -1)
    lay.texel_xy = np.stack([lay.origin[chart, 0] + i, lay.origin[chart, 1] + j], -1).astype(np.int32)


def _write_texcoords(spec: mujoco.MjSpec, lay: Layout) -> None:
    for m, name in enumerate(lay.mesh_names):
        f0, f1 = lay.mesh_tris[m]
        st = lay.tri_st[f0:f1].astype(np.float64)  # [T, 3, 2]
        c = lay.tri_chart[f0:f1]
        n = lay.size[c].astype(np.float64)[:, None, :]
        o = lay.origin[c].astype(np.float64)[:, None, :]
        px = o + 0.5 + st * (n - 1.0)
        uv = px / np.array([lay.width, lay.height], dtype=np.float64)
        mesh = spec.mesh(name)
        mesh.usertexcoord = uv.reshape(-1).tolist()
        mesh.userfacetexcoord = np.arange(3 * (f1 - f0)).tolist()


def use_atlas_material(spec: mujoco.MjSpec, lay: Layout) -> None:
    """Add the atlas texture and its emission-only material, and give it to every mesh geom of
    ``lay`` (rgba white, emission 1: the shown colour is the texture's)."""
    tex = spec.add_texture(name=ATLAS_TEXTURE, type=mujoco.mjtTexture.mjTEXTURE_2D,
                           width=lay.width, height=lay.height, nchannel=3)
    tex.data = bytes(lay.width * lay.height * 3)
    mat = spec.add_material(name=ATLAS_MATERIAL, rgba=[1.0, 1.0, 1.0, 1.0], emission=1.0,
                            specular=0.0, shininess=0.0, reflectance=0.0)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = ATLAS_TEXTURE
    mat.texuniform = False
    mat.texrepeat = [1.0, 1.0]
    spec.add_material(name=DYNAMIC_MATERIAL, rgba=[1.0, 1.0, 1.0, 1.0], emission=1.0, specular=0.0,
                      shininess=0.0, reflectance=0.0)
    names = set(lay.mesh_names)
    for g in spec.geoms:
        if g.meshname in names:
            g.material = ATLAS_MATERIAL
            g.rgba = [1.0, 1.0, 1.0, 1.0]
