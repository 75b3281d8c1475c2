"""Light transport of the bake: direct light with ray-cast shadows plus diffuse bounces.

Per texel of the atlas: irradiance from every area light (stratified samples over its rectangle),
point/spot source and the sun, each tested for visibility with Embree (``embreex``); then
``bounces`` diffuse bounces by gathering: ``rays`` cosine-distributed rays per texel find the texel
they hit once, and each bounce is a gather over those fixed hits, ``E_k+1 = pi * mean(L_k[hit])``
(emitters and escaping rays contribute nothing there: emission is in the direct term). The
indirect irradiance is smoothed by a 3x3 box inside each chart. Radiance leaving a texel:
``albedo / pi * (E_direct + E_indirect)``, or the emitted radiance on emissive materials.

Random numbers come from one ``numpy`` generator seeded by ``seed``, drawn in a fixed order, and
every ray query is independent, so a bake is the same bit for bit in any process.
"""

from __future__ import annotations

from dataclasses import dataclass

import embreex.mesh_construction as embree_mesh
import embreex.rtcore_scene as embree_scene
import numpy as np

from sim.light.atlas import Layout
from sim.light.emitters import AreaLight, Emitters, PointLight
from sim.light.geometry import Surfaces

EPS = 1e-3  # m: ray origin offset along the normal


@dataclass(frozen=True)
class BakeParams:
    """Sampling of a bake: ``area_samples`` per area light and texel (a square number),
    ``rays`` gather rays per texel, ``bounces`` diffuse bounces, ``seed``."""

    area_samples: int = 4
    rays: int = 32
    bounces: int = 3
    seed: int = 0

    def __post_init__(self) -> None:
        r = int(round(np.sqrt(self.area_samples)))
        if r < 1 or r * r != self.area_samples:
            raise ValueError(f"area_samples must be a square number >= 1, got {self.area_samples}")
        if self.rays < 1:
            raise ValueError(f"rays must be >= 1, got {self.rays}")
        if not 0 <= self.bounces <= 8:
            raise ValueError(f"bounces must lie in [0, 8], got {self.bounces}")


class Tracer:
    """Embree scenes of the surfaces: all triangles (gather hits) and the occluders (all but the
    emissive sky panels, so sun rays leave through the windows)."""

    def __init__(self, surf: Surfaces, transparent: np.ndarray) -> None:
        self._all = embree_scene.EmbreeScene()
        embree_mesh.TriangleMesh(self._all, surf.tris)
        self._occ = embree_scene.EmbreeScene()
        keep = ~transparent
        embree_mesh.TriangleMesh(self._occ, surf.tris[keep] if keep.any() else surf.tris[:1] * 0)
        self.rays = 0

    def visible(self, origin: np.ndarray, direction: np.ndarray, dist: np.ndarray) -> np.ndarray:
        """bool [n]: nothing occludes the segment of length ``dist`` along unit ``direction``."""
        if not len(origin):
            return np.zeros(0, dtype=bool)
        self.rays += len(origin)
        hit = self._occ.run(origin.astype(np.float32), direction.astype(np.float32),
                            dists=dist.astype(np.float32), query="OCCLUDED")
        return np.asarray(hit) < 0

    def intersect(self, origin: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, ...]:
        """(triangle id or -1, u, v) of the first hit of each ray."""
        self.rays += len(origin)
        r = self._all.run(origin.astype(np.float32), direction.astype(np.float32), output=1)
        return np.asarray(r["primID"]), np.asarray(r["u"]), np.asarray(r["v"])


def _area(tr: Tracer, p: np.ndarray, n: np.ndarray, light: AreaLight, samples: int,
          rng: np.random.Generator) -> np.ndarray:
    e1, e2, c = np.asarray(light.e1), np.asarray(light.e2), np.asarray(light.corner)
    ln = np.asarray(light.normal)
    area = float(np.linalg.norm(np.cross(e1, e2)))
    out = np.zeros(len(p))
    # texels in front of the light's emitting side only
    front = ((p - c) @ ln) > 0
    idx = np.flatnonzero(front)
    if not len(idx):
        return out
    r = int(round(np.sqrt(samples)))
    jit = rng.random((samples, len(idx), 2))
    for k in range(samples):
        a = (k % r + jit[k, :, 0]) / r
        b = (k // r + jit[k, :, 1]) / r
        q = c + a[:, None] * e1 + b[:, None] * e2
        w = q - p[idx]
        d2 = np.maximum((w * w).sum(1), 1e-4)
        d = np.sqrt(d2)
        u = w / d[:, None]
        g = np.clip((u * n[idx]).sum(1), 0, None) * np.clip(-(u @ ln), 0, None) / d2
        ok = g > 0
        if not ok.any():
            continue
        o = p[idx[ok]] + n[idx[ok]] * EPS
        vis = tr.visible(o, u[ok], np.maximum(d[ok] - 2 * EPS, 0.0))
        contrib = np.zeros(len(idx))
        contrib[np.flatnonzero(ok)[vis]] = g[ok][vis]
        out[idx] += contrib * area / samples
    return out


def _point(tr: Tracer, p: np.ndarray, n: np.ndarray, light: PointLight) -> np.ndarray:
    w = np.asarray(light.pos) - p
    d2 = np.maximum((w * w).sum(1), 0.01)
    d = np.sqrt(d2)
    u = w / d[:, None]
    cos_axis = -(u @ np.asarray(light.axis))
    outer = np.cos(np.deg2rad(light.cone_deg))
    inner = np.cos(np.deg2rad(light.cone_deg * 0.8))
    cone = np.clip((cos_axis - outer) / max(inner - outer, 1e-6), 0.0, 1.0)
    cone = cone * cone * (3 - 2 * cone)
    g = np.clip((u * n).sum(1), 0, None) * cone / d2
    out = np.zeros(len(p))
    ok = np.flatnonzero(g > 0)
    vis = tr.visible(p[ok] + n[ok] * EPS, u[ok], np.maximum(d[ok] - 0.05, 0.0))
    out[ok[vis]] = g[ok][vis]
    return out


def direct_irradiance(tr: Tracer, surf: Surfaces, em: Emitters, params: BakeParams,
                      rng: np.random.Generator) -> np.ndarray:
    """float64 [N, 3] direct irradiance per texel."""
    p, n = surf.pos, surf.normal
    e = np.zeros((len(p), 3))
    for light in em.areas:
        e += _area(tr, p, n, light, params.area_samples, rng)[:, None] * np.asarray(light.radiance)
    for light in em.points:
        e += _point(tr, p, n, light)[:, None] * np.asarray(light.intensity)
    if em.sun is not None:
        to_sun = -np.asarray(em.sun.direction)
        cos = n @ to_sun
        ok = np.flatnonzero(cos > 0)
        dirs = np.broadcast_to(to_sun, (len(ok), 3))
        vis = tr.visible(p[ok] + n[ok] * EPS, dirs, np.full(len(ok), 1e3))
        e[ok[vis]] += cos[ok[vis], None] * np.asarray(em.sun.irradiance)
    return e


def _tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    t = np.cross(n, a)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    return t, np.cross(n, t)


def gather_hits(tr: Tracer, lay: Layout, surf: Surfaces, rays: int, rng: np.random.Generator,
                chunk: int = 1 << 18) -> np.ndarray:
    """int32 [N, rays] texel hit by each gather ray (-1: escaped, back face or emitter)."""
    n_tex = len(surf.pos)
    flat_to_texel = np.full(lay.width * lay.height, -1, dtype=np.int64)
    flat_to_texel[lay.texel_xy[:, 1].astype(np.int64) * lay.width + lay.texel_xy[:, 0]] = np.arange(n_tex)
    hits = np.full((n_tex, rays), -1, dtype=np.int32)
    t1, t2 = _tangents(surf.normal)
    r = int(np.ceil(np.sqrt(rays)))
    k = np.arange(rays)
    base = np.stack([(k % r + 0.5) / r, (k // r + 0.5) / r], -1)  # stratified pattern
    for a in range(0, n_tex, chunk):
        b = min(a + chunk, n_tex)
        m = b - a
        shift = rng.random((m, 1, 2))
        uv = (base[None] + shift) % 1.0  # Cranley-Patterson rotation per texel
        rad = np.sqrt(uv[..., 0])
        phi = 2 * np.pi * uv[..., 1]
        x, y = rad * np.cos(phi), rad * np.sin(phi)
        z = np.sqrt(np.clip(1 - uv[..., 0], 0, None))
        d = (x[..., None] * t1[a:b, None] + y[..., None] * t2[a:b, None] + z[..., None] * surf.normal[a:b, None])
        o = np.repeat(surf.pos[a:b] + surf.normal[a:b] * EPS, rays, axis=0)
        d = d.reshape(-1, 3)
        tri, bu, bv = tr.intersect(o, d)
        ok = tri >= 0
        tex = np.full(len(tri), -1, dtype=np.int64)
        tex[ok] = flat_to_texel[lay.texel_of(tri[ok], bu[ok], bv[ok])]
        good = tex >= 0
        back = np.zeros(len(tri), dtype=bool)
        back[good] = (surf.normal[tex[good]] * d[good]).sum(1) > 0
        tex[back] = -1
        hits[a:b] = tex.reshape(m, rays)
    return hits


def _chart_smooth(lay: Layout, values: np.ndarray) -> np.ndarray:
    """3x3 box average of per-texel ``values`` [N, 3] over neighbours of the same chart."""
    w, h = lay.width, lay.height
    img = np.zeros((h, w, 3))
    cid = np.full((h, w), -1, dtype=np.int64)
    x, y = lay.texel_xy[:, 0], lay.texel_xy[:, 1]
    img[y, x] = values
    cid[y, x] = lay.texel_chart
    acc = np.zeros_like(values)
    cnt = np.zeros(len(values))
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            yy, xx = np.clip(y + dy, 0, h - 1), np.clip(x + dx, 0, w - 1)
            same = cid[yy, xx] == lay.texel_chart
            acc += np.where(same[:, None], img[yy, xx], 0.0)
            cnt += same
    return acc / cnt[:, None]


def bake_radiance(lay: Layout, surf: Surfaces, em: Emitters, params: BakeParams) -> tuple[np.ndarray, dict]:
    """Linear radiance per texel, float64 [N, 3], and a dict of statistics (rays, texels)."""
    rng = np.random.default_rng(params.seed)
    emissive = np.zeros(len(surf.pos), dtype=bool)
    emitted = np.zeros((len(surf.pos), 3))
    sky_like = np.zeros(len(surf.mesh_material), dtype=bool)
    for k, mat in enumerate(surf.mesh_material):
        if mat in em.surfaces:
            sel = surf.texel_mesh == k
            emissive |= sel
            emitted[sel] = em.surfaces[mat]
        sky_like[k] = mat is not None and mat.startswith("sky")
    tr = Tracer(surf, sky_like[surf.tri_mesh])
    e_dir = direct_irradiance(tr, surf, em, params, rng)
    rho = surf.albedo / np.pi
    radiance = rho * e_dir
    if params.bounces:
        hits = gather_hits(tr, lay, surf, params.rays, rng)
        valid = hits >= 0
        idx = np.where(valid, hits, 0)
        hit_emissive = emissive[idx] & valid
        valid &= ~hit_emissive
        for _ in range(params.bounces):
            gathered = np.stack([np.where(valid, radiance[:, c].astype(np.float32)[idx], 0.0).mean(axis=1)
                                 for c in range(3)], -1)
            e_ind = _chart_smooth(lay, np.pi * gathered.astype(np.float64))
            radiance = rho * (e_dir + e_ind)
    radiance[emissive] = emitted[emissive]
    return radiance, {"rays": tr.rays, "texels": len(surf.pos)}
