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


@dataclass
class _Charts:
    """Charts of one mesh (arrays over charts ``C``) and its triangles' chart and parameters."""

    kind: np.ndarray     # int8 [C]
    corner: np.ndarray   # float64 [C, 3]
    e1: np.ndarray       # float64 [C, 3]
    e2: np.ndarray       # float64 [C, 3]
    normals: np.ndarray  # float64 [C, 4, 3]
    uv: np.ndarray       # float64 [C, 4, 2]
    size: np.ndarray     # int64 [C, 2] (nu, nv)
    tri_chart: np.ndarray  # int64 [T]
    tri_st: np.ndarray     # float64 [T, 3, 2]


def _quad_pairs(vert: np.ndarray, face: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which consecutive triangles ``k, k + 1`` form a parallelogram quad, and its corners.

    Returns ``ok`` bool ``[T - 1]`` and, per pair, the corner vertices ``[T - 1, 4]`` in chart
    order (x, s1, s2, y: s1, s2 the shared edge in the first triangle's order) and the
    roles ``[T - 1, 2, 3]`` of each triangle's vertices (0 = x, 1 = s1, 2 = s2, 3 = y)."""
    a, b = face[:-1], face[1:]
    eq = a[:, :, None] == b[:, None, :]                 # [K, 3 (a), 3 (b)]
    in_b, in_a = eq.any(2), eq.any(1)
    ok = (in_b.sum(1) == 2) & (in_a.sum(1) == 2)
    k = np.flatnonzero(ok)
    x = a[k][~in_b[k]]
    y = b[k][~in_a[k]]
    shared = a[k][in_b[k]].reshape(-1, 2)
    s1, s2 = shared[:, 0], shared[:, 1]
    lhs, rhs = vert[x] + vert[y], vert[s1] + vert[s2]
    para = np.all(np.abs(lhs - rhs) <= 1e-7 + 1e-5 * np.abs(rhs), axis=1)  # np.allclose(atol=1e-7)
    ok[k[~para]] = False
    corners = np.zeros((len(a), 4), dtype=np.int64)
    corners[k] = np.stack([x, s1, s2, y], 1)
    c = corners[:, None, None, :]
    roles = np.stack([np.argmax(a[:, :, None] == c[:, 0], axis=2),
                      np.argmax(b[:, :, None] == c[:, 0], axis=2)], axis=1)
    return ok, corners, roles


def _charts_of_mesh(vert: np.ndarray, face: np.ndarray, normal: np.ndarray, uv: np.ndarray,
                    texel: float) -> _Charts:
    """Charts of one mesh: consecutive triangle pairs forming a parallelogram become quad charts
    (greedily from the first triangle), the others triangle charts; charts smaller than half a
    texel become one-texel point charts."""
    n = len(face)
    ok, corners, roles = _quad_pairs(vert, face) if n > 1 else (np.zeros(0, bool), None, None)
    start = []  # (triangle index, is quad)
    k = 0
    okl = ok.tolist()
    while k < n:
        if k + 1 < n and okl[k]:
            start.append((k, True))
            k += 2
        else:
            start.append((k, False))
            k += 1
    first = np.array([t for t, _ in start], dtype=np.int64)
    quad = np.array([q for _, q in start], dtype=bool)
    idx = np.concatenate([face[first], face[first][:, 2:3]], axis=1)  # triangle charts: a0 a1 a2 a2
    if quad.any():
        idx[quad] = corners[first[quad]]
    corner = vert[idx[:, 0]]
    e1, e2 = vert[idx[:, 1]] - corner, vert[idx[:, 2]] - corner
    chart_of = np.repeat(np.arange(len(first)), np.where(quad, 2, 1))
    tri_st = np.zeros((n, 3, 2))
    tri_st[:] = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]
    if quad.any():
        st_of_role = np.array([(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)])
        q = first[quad]
        tri_st[q] = st_of_role[roles[q, 0]]
        tri_st[q + 1] = st_of_role[roles[q, 1]]
    l1, l2 = np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1)
    point = np.maximum(l1, l2) < 0.5 * texel
    nu = np.where(point, 1, np.clip(np.ceil(l1 / texel) + 1, 2, MAX_CHART)).astype(np.int64)
    nv = np.where(point, 1, np.clip(np.ceil(l2 / texel) + 1, 2, MAX_CHART)).astype(np.int64)
    kind = np.where(point, KIND_POINT, np.where(quad, KIND_QUAD, KIND_TRI)).astype(np.int8)
    return _Charts(kind=kind, corner=corner, e1=e1, e2=e2, normals=normal[idx], uv=uv[idx],
                   size=np.stack([nu, nv], 1), tri_chart=chart_of, tri_st=tri_st)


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
    all_charts: list[_Charts] = []
    n_charts = 0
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
        charts = _charts_of_mesh(vert, face, normal, uv, texel)
        tri_chart.append(charts.tri_chart + n_charts)
        geom = spec.geom(name)
        materials.append(geom.material or None)
        rgba.append(list(geom.rgba))
        tri_st.append(charts.tri_st)
        all_charts.append(charts)
        chart_mesh.append(np.full(len(charts.kind), m, dtype=np.int32))
        n_charts += len(charts.kind)
        mesh_tris.append((base, base + len(face)))
        base += len(face)
    def cat(field: str) -> np.ndarray:
        return np.concatenate([getattr(c, field) for c in all_charts])

    sizes = cat("size")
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
        kind=cat("kind"), mesh=np.concatenate(chart_mesh),
        corner=cat("corner"), e1=cat("e1"), e2=cat("e2"), normals=cat("normals"), uv=cat("uv"),
        texel_chart=np.zeros(0, np.int32), texel_st=np.zeros((0, 2)), texel_xy=np.zeros((0, 2), np.int32),
    )
    _texels(lay)
    _write_texcoords(spec, lay)
    return lay


def texel_areas(lay: Layout) -> np.ndarray:
    """float64 ``[N]``: the surface area (m^2) each texel stands for: its chart's area (a
    parallelogram for quad charts, half of it for triangle charts) over the chart's texel count.
    Charts have at least 2 x 2 texels and their edges round up, so this is often well below the
    nominal ``texel ** 2``."""
    area = np.linalg.norm(np.cross(lay.e1, lay.e2), axis=1)
    area = np.where(lay.kind == KIND_TRI, 0.5 * area, area)
    count = lay.size[:, 0].astype(np.float64) * lay.size[:, 1]
    return (area / count)[lay.texel_chart]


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
