"""Light transport of the bake: direct light with ray-cast shadows plus diffuse bounces.

Per texel of the atlas: irradiance from every area light (stratified samples over its rectangle),
point/spot source and the sun, each tested for visibility with Embree (``embreex``); then
``bounces`` diffuse bounces, computed at every ``step``-th texel (columns and rows of its chart):

- the first bounce (light reflected once, from the directly lit surfaces) combines, by multiple
  importance sampling (:func:`first_bounce`), the gather rays below with ``rays`` texels drawn in
  proportion to their directly lit radiance and tested for visibility. A small source lighting a
  small patch (a lamp's pool, a night light) is then found by every texel sample instead of by
  the few hemisphere rays that happen to hit it, so the ceiling it lights is smooth, not blotchy,
  while near and large surfaces keep the hemisphere rays' low variance;
- each further bounce is a gather of the previous bounce's radiance over ``rays``
  cosine-distributed rays cast once per gathering texel, ``E_k+1 = pi * mean(albedo/pi E_k[hit])``.

Emitters and escaping rays contribute nothing there (emission is in the direct term). Each block of
texels takes its gathering texel's indirect irradiance, smoothed by ``smooth`` passes of a 3x3 box
inside each chart. Radiance leaving a texel: ``albedo / pi * (E_direct + E_1 + E_2 + ...)``, or the
emitted radiance on emissive materials.

Random numbers come from one ``numpy`` generator seeded by ``seed``, drawn in a fixed order, and
every ray query is independent, so a bake is the same bit for bit in any process.
"""

from __future__ import annotations

from dataclasses import dataclass

import embreex.mesh_construction as embree_mesh
import embreex.rtcore_scene as embree_scene
import numpy as np

from sim.light.atlas import Layout, texel_areas
from sim.light.emitters import AreaLight, Emitters, PointLight
from sim.light.geometry import Surfaces

EPS = 1e-3  # m: ray origin offset along the normal


@dataclass(frozen=True)
class BakeParams:
    """Sampling of a bake: atlas ``texel`` edge (m), ``area_samples`` per area light and texel (a
    square number), ``rays`` gather rays per gathering texel (every ``step``-th column and row of a chart),
    ``bounces`` diffuse bounces, ``smooth`` passes of the 3x3 in-chart box over the indirect
    irradiance, ``seed``."""

    texel: float = 0.05
    area_samples: int = 4
    rays: int = 128
    bounces: int = 3
    step: int = 3
    smooth: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0.005 <= self.texel <= 1.0:
            raise ValueError(f"texel must lie in [0.005, 1] m, got {self.texel}")
        r = int(round(np.sqrt(self.area_samples)))
        if r < 1 or r * r != self.area_samples:
            raise ValueError(f"area_samples must be a square number >= 1, got {self.area_samples}")
        if self.rays < 1:
            raise ValueError(f"rays must be >= 1, got {self.rays}")
        if self.step < 1 or self.smooth < 0:
            raise ValueError(f"step must be >= 1 and smooth >= 0, got {self.step}, {self.smooth}")
        if not 0 <= self.bounces <= 8:
            raise ValueError(f"bounces must lie in [0, 8], got {self.bounces}")


#: named bake qualities: ``full`` (the defaults) and ``draft`` (2x coarser texels, a quarter of the
#: gather rays, 2 bounces: about 10x faster, for tests and quick looks)
BAKE_QUALITIES: dict[str, BakeParams] = {
    "full": BakeParams(),
    "draft": BakeParams(texel=0.1, area_samples=1, rays=32, bounces=2, step=3, smooth=2),
}


def bake_params(quality: str | None = None) -> BakeParams:
    """The :data:`BAKE_QUALITIES` entry ``quality``; None = the environment's
    ``PANONAV_BAKE_QUALITY`` (default ``"full"``). Unknown names raise ValueError."""
    import os

    name = quality if quality is not None else os.environ.get("PANONAV_BAKE_QUALITY", "full")
    if name not in BAKE_QUALITIES:
        src = "quality" if quality is not None else "PANONAV_BAKE_QUALITY"
        raise ValueError(f"{src}: unknown bake quality {name!r}; valid: {sorted(BAKE_QUALITIES)}")
    return BAKE_QUALITIES[name]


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
    jit = rng.random((samples, len(idx), 2), dtype=np.float32)
    p32, n32 = p[idx].astype(np.float32), n[idx].astype(np.float32)
    c32, e1f, e2f, lnf = (x.astype(np.float32) for x in (c, e1, e2, ln))
    acc = np.zeros(len(idx), dtype=np.float32)
    for k in range(samples):
        a = (k % r + jit[k, :, 0]) / np.float32(r)
        b = (k // r + jit[k, :, 1]) / np.float32(r)
        w = c32 + a[:, None] * e1f + b[:, None] * e2f - p32
        d2 = np.maximum(np.einsum("ij,ij->i", w, w), np.float32(1e-4))
        d = np.sqrt(d2)
        cos_r = np.einsum("ij,ij->i", w, n32) / d
        cos_l = -(w @ lnf) / d
        g = np.where((cos_r > 0) & (cos_l > 0), cos_r * cos_l / d2, np.float32(0.0))
        ok = np.flatnonzero(g > 0)
        if not len(ok):
            continue
        vis = tr.visible(p32[ok] + n32[ok] * np.float32(EPS), w[ok] / d[ok, None],
                         np.maximum(d[ok] - np.float32(2 * EPS), np.float32(0.0)))
        acc[ok[vis]] += g[ok[vis]]
    # A Lambertian source of radiance L gives at most pi L (it would fill the hemisphere): the
    # bound removes the 1/d^2 spikes of texels touching the light's rectangle (window sills).
    out[idx] = np.minimum(acc.astype(np.float64) * area / samples, np.pi)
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
    a = np.where(np.abs(n[:, :1]) < 0.9, np.eye(3, dtype=n.dtype)[:1], np.eye(3, dtype=n.dtype)[1:2])
    t = np.cross(n, a)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    return t, np.cross(n, t)


def _flat_to_texel(lay: Layout) -> np.ndarray:
    out = np.full(lay.width * lay.height, -1, dtype=np.int64)
    out[lay.texel_xy[:, 1].astype(np.int64) * lay.width + lay.texel_xy[:, 0]] = np.arange(lay.ntexel)
    return out


def gather_set(lay: Layout, step: int) -> tuple[np.ndarray, np.ndarray]:
    """Texels that gather (every ``step``-th column and row inside their chart, from the block
    centres) and, per texel, the position in that set of the gathering texel of its block."""
    loc = lay.texel_xy - lay.origin[lay.texel_chart]
    size = lay.size[lay.texel_chart]
    centre = np.minimum(loc - loc % step + step // 2, size - 1)
    rep_xy = lay.origin[lay.texel_chart] + centre
    flat = _flat_to_texel(lay)
    rep = flat[rep_xy[:, 1].astype(np.int64) * lay.width + rep_xy[:, 0]]
    which = np.flatnonzero((loc == centre).all(axis=1))
    slot = np.full(lay.ntexel, -1, dtype=np.int64)
    slot[which] = np.arange(len(which))
    return which, slot[rep]


def gather_hits(tr: Tracer, lay: Layout, surf: Surfaces, which: np.ndarray, rays: int,
                rng: np.random.Generator, chunk: int = 1 << 16) -> np.ndarray:
    """int32 [len(which), rays]: texel hit by each gather ray of texels ``which`` (-1: escaped or
    a back face); a stratified cosine-distributed pattern, spun about the normal per texel."""
    flat_to_texel = _flat_to_texel(lay)
    hits = np.full((len(which), rays), -1, dtype=np.int32)
    r = int(np.ceil(np.sqrt(rays)))
    k = np.arange(rays)
    u1, u2 = (k % r + 0.5) / r, ((k // r + 0.5) / r + 0.5 * (k % 2) / r) % 1.0  # stratified
    rad, phi = np.sqrt(u1), 2 * np.pi * u2
    pattern = np.stack([rad * np.cos(phi), rad * np.sin(phi), np.sqrt(1 - u1)], -1).astype(np.float32)
    spin = rng.random(len(which)) * 2 * np.pi  # random rotation about the normal per texel
    for a in range(0, len(which), chunk):
        sel = which[a: a + chunk]
        m = len(sel)
        n = surf.normal[sel]
        t1, t2 = _tangents(n)
        c, s_ = np.cos(spin[a: a + m])[:, None], np.sin(spin[a: a + m])[:, None]
        frame = np.stack([c * t1 + s_ * t2, c * t2 - s_ * t1, n], 1).astype(np.float32)  # [m, 3, 3]
        d = np.matmul(pattern[None], frame).reshape(-1, 3)
        o = np.repeat((surf.pos[sel] + surf.normal[sel] * EPS).astype(np.float32), rays, axis=0)
        tri, bu, bv = tr.intersect(o, d)
        ok = np.flatnonzero(tri >= 0)
        tex = np.full(len(tri), -1, dtype=np.int64)
        tex[ok] = flat_to_texel[lay.texel_of(tri[ok], bu[ok], bv[ok])]
        good = np.flatnonzero(tex >= 0)
        back = (surf.normal[tex[good]].astype(np.float32) * d[good]).sum(1) > 0
        tex[good[back]] = -1
        hits[a: a + m] = tex.reshape(m, rays)
    return hits


LUMA = np.array([0.2126, 0.7152, 0.0722])


def first_bounce(tr: Tracer, surf: Surfaces, which: np.ndarray, radiance: np.ndarray,
                 emissive: np.ndarray, area: np.ndarray, hits: np.ndarray, samples: int,
                 rng: np.random.Generator, chunk: int = 1 << 14) -> np.ndarray:
    """Irradiance float64 ``[len(which), 3]`` at texels ``which`` from the light the surfaces
    reflect once (``radiance`` float64 ``[N, 3]``: the directly lit radiance; ``emissive`` texels
    are left out), by multiple importance sampling with the balance heuristic of two strategies:

    - the cosine-distributed gather rays ``hits`` (int ``[len(which), R]``, texel hit or -1), pdf
      ``cos_p / pi`` per solid angle: good for large and near surfaces;
    - ``samples`` texels per receiver drawn in proportion to their reflected power (luminance
      times ``area``, float64 ``[N]`` m^2 per texel, :func:`sim.light.atlas.texel_areas`), each
      tested for visibility, pdf ``P(q) r^2 / (A_q cos_q)`` per solid angle: good for a small
      bright patch (a lamp's pool of light, a sun patch) that few rays hit.

    Every sample of either kind adds ``L_q cos_p / (R cos_p / pi + samples P(q) r^2 / (A_q cos_q))``."""
    out = np.zeros((len(which), 3))
    lum = np.where(emissive, 0.0, np.maximum(radiance @ LUMA, 0.0))
    power = lum * area
    total = float(power.sum())
    if total <= 0.0 or not len(which):
        return out
    cdf = np.cumsum(power) / total
    n_ray = hits.shape[1]

    def geometry(p: np.ndarray, n: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, ...]:
        """Receivers at ``p`` (normals ``n``) [m, 1, 3] to texels ``q`` [m, s]: squared distance,
        unit direction, and the cosines at both ends (unclipped)."""
        d = surf.pos[q] - p
        r2 = np.maximum((d * d).sum(-1), 1e-12)
        u = d / np.sqrt(r2)[..., None]
        return r2, u, (u * n).sum(-1), -(u * surf.normal[q]).sum(-1)

    def add(rows: np.ndarray, q: np.ndarray, keep: np.ndarray, geo: tuple[np.ndarray, ...]) -> None:
        r2, _, cos_p, cos_q = geo
        cos_p, cos_q = np.clip(cos_p, 0.0, 1.0), np.maximum(cos_q, 1e-6)
        denom = n_ray * cos_p / np.pi + samples * lum[q] * r2 / (total * cos_q)  # P(q)/A_q = lum/total
        f = np.where(keep & (denom > 0), cos_p / np.where(denom > 0, denom, 1.0), 0.0)
        out[rows] += np.einsum("ms,msc->mc", f, radiance[q])

    per = max(1, chunk // max(samples, n_ray))
    for a in range(0, len(which), per):
        rows = np.arange(a, min(a + per, len(which)))
        sel = which[rows]
        p, n = surf.pos[sel][:, None], surf.normal[sel][:, None]
        h = np.maximum(hits[rows], 0)
        add(rows, h, (hits[rows] >= 0) & ~emissive[h], geometry(p, n, h))
        q = np.minimum(np.searchsorted(cdf, rng.random((len(sel), samples)), side="right"),
                       len(cdf) - 1)
        geo = geometry(p, n, q)
        r2, u, cos_p, cos_q = geo
        ok = (cos_p > 0) & (cos_q > 0) & (lum[q] > 0)
        i, j = np.nonzero(ok)
        vis = np.zeros(ok.shape, dtype=bool)
        vis[i, j] = tr.visible(p[i, 0] + n[i, 0] * EPS, u[i, j],
                               np.maximum(np.sqrt(r2[i, j]) - 2 * EPS, 0.0))
        add(rows, q, vis, geo)
    return out


def chart_neighbours(lay: Layout) -> np.ndarray:
    """int64 [N, 9]: the texel itself and its 8 atlas neighbours of the same chart (else itself)."""
    flat = _flat_to_texel(lay)
    x, y = lay.texel_xy[:, 0].astype(np.int64), lay.texel_xy[:, 1].astype(np.int64)
    me = np.arange(lay.ntexel)
    out = np.empty((lay.ntexel, 9), dtype=np.int64)
    k = 0
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            xx, yy = np.clip(x + dx, 0, lay.width - 1), np.clip(y + dy, 0, lay.height - 1)
            nb = flat[yy * lay.width + xx]
            same = (nb >= 0) & (lay.texel_chart[np.maximum(nb, 0)] == lay.texel_chart)
            out[:, k] = np.where(same, nb, -1)
            k += 1
    return np.where(out >= 0, out, me[:, None])


def _chart_smooth(nb: np.ndarray, values: np.ndarray) -> np.ndarray:
    """3x3 box average of per-texel ``values`` [N, 3] over same-chart neighbours ``nb``
    (missing neighbours count as the texel itself)."""
    return values[nb].mean(axis=1)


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
        which, slot = gather_set(lay, params.step)
        nb = chart_neighbours(lay)

        def spread(e_at_gather: np.ndarray) -> np.ndarray:  # blocks take their gatherer's value
            e = e_at_gather[slot]
            for _ in range(params.smooth):
                e = _chart_smooth(nb, e)
            return e

        hits = gather_hits(tr, lay, surf, which, params.rays, rng)
        e_k = spread(first_bounce(tr, surf, which, radiance, emissive, texel_areas(lay), hits,
                                  params.rays, rng))
        e_ind = e_k
        if params.bounces > 1:
            valid = hits >= 0
            idx = np.where(valid, hits, 0)
            valid &= ~emissive[idx]
            weight = valid.astype(np.float32) / np.float32(params.rays)
            for _ in range(params.bounces - 1):
                lin = (rho * e_k).astype(np.float32)  # the light reflected k times
                gathered = np.stack([(lin[:, c][idx] * weight).sum(axis=1) for c in range(3)], -1)
                e_k = spread(np.pi * gathered.astype(np.float64))
                e_ind = e_ind + e_k
        radiance = rho * (e_dir + e_ind)
    radiance[emissive] = emitted[emissive]
    return radiance, {"rays": tr.rays, "texels": len(surf.pos)}
