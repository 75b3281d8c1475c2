"""Baking a scene's variants and switching between their atlases.

:class:`BakedLighting` lives on a scene built with ``lighting="baked"`` (``scene.bake``): it holds
the atlas layout, bakes a variant on demand (or loads it from :mod:`sim.light.cache`), keeps the
atlases in memory and shows one through :func:`sim.light.display.show_atlas`.

A bake of variant V sets the model's bodies to V (moved chairs, open cabinets, clutter, shutters,
curtains), ray-casts the static geometry in that state and restores the scene's current variant.
"""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from sim.light import cache
from sim.light.atlas import Layout
from sim.light.display import lights_off, show_atlas
from sim.light.dynamic import DynamicShading
from sim.light.emitters import Emitters, variant_emitters
from sim.light.geometry import extract_surfaces
from sim.light.transport import BakeParams, bake_radiance

BAKE_VERSION = 2  # bump when the transport's results change (the key also hashes the sources)
_SOURCES = ("atlas.py", "emitters.py", "geometry.py", "transport.py")


@lru_cache(maxsize=1)
def _source_digest() -> str:
    """SHA-256 of the modules whose code decides a bake's result (stale caches never match)."""
    here = Path(__file__).parent
    return hashlib.sha256(b"".join((here / n).read_bytes() for n in _SOURCES)).hexdigest()


@dataclass
class BakeResult:
    """One baked variant: float16 linear radiance ``atlas`` [H, W, 3], the wall and CPU seconds
    it took (0 when loaded from the cache), ray count, texel count and whether it came from the
    cache."""

    atlas: np.ndarray
    seconds: float
    rays: int
    texels: int
    cached: bool
    cpu_seconds: float = 0.0


@dataclass
class BakedLighting:
    """Baked lighting of one built scene (see the module doc). ``use_cache``: read and write the
    disk cache (default: unless the environment sets ``PANONAV_BAKE_NO_CACHE=1``)."""

    layout: Layout
    params: BakeParams = field(default_factory=BakeParams)
    use_cache: bool = field(default_factory=lambda: os.environ.get("PANONAV_BAKE_NO_CACHE") != "1")
    atlases: dict[str, BakeResult] = field(default_factory=dict)
    dynamic: DynamicShading | None = None
    _texel_pos: np.ndarray | None = None
    _shade_src: tuple[str, np.ndarray, np.ndarray] | None = None

    def emitters(self, scene, name: str) -> Emitters:
        """The sources of variant ``name`` of ``scene``."""
        v = scene.variant_spec(name)
        idx = scene.index
        return variant_emitters(idx.lights, {**v, "name": name}, idx.presets, idx.intensity, idx.centre)

    def key(self, scene, name: str) -> str:
        """Cache key: the expanded spec, the variant, the presets, seed, layout and bake settings."""
        lay = self.layout
        return cache.bake_key({
            "version": BAKE_VERSION, "code": _source_digest(), "spec": scene.spec.data,
            "variant": scene.variant_spec(name), "presets": scene.index.presets, "seed": scene.seed,
            "params": asdict(self.params), "layout": [lay.width, lay.height, lay.ntexel, lay.texel],
            "emitters": repr(self.emitters(scene, name)),
        })

    def bake(self, scene, name: str) -> BakeResult:
        """Atlas of variant ``name``: from memory, the disk cache, or a fresh bake (then cached)."""
        if name in self.atlases:
            return self.atlases[name]
        key = self.key(scene, name)
        path = cache.cache_path(scene.name, name, key)
        shape = (self.layout.height, self.layout.width)
        if self.use_cache:
            atlas = cache.load(path, shape)
            if atlas is not None:
                res = BakeResult(atlas, 0.0, 0, self.layout.ntexel, True)
                self.atlases[name] = res
                return res
        res = self._fresh(scene, name)
        if self.use_cache:
            cache.save(path, res.atlas)
        self.atlases[name] = res
        return res

    def _fresh(self, scene, name: str) -> BakeResult:
        t0, c0 = time.perf_counter(), time.process_time()
        em = self.emitters(scene, name)
        model = scene.model
        current = scene.variant
        data = mujoco.MjData(model)
        try:
            v = scene.variant_spec(name)
            scene.index.apply(model, {**v, "ground": []})
            mujoco.mj_kinematics(model, data)
            surf = extract_surfaces(model, data, self.layout)
        finally:
            if current:
                v = scene.variant_spec(current)
                scene.index.apply(model, {**v, "ground": []})
            lights_off(model)
        radiance, stats = bake_radiance(self.layout, surf, em, self.params)
        lay = self.layout
        atlas = np.zeros((lay.height, lay.width, 3), dtype=np.float16)
        atlas[lay.texel_xy[:, 1], lay.texel_xy[:, 0]] = radiance.astype(np.float16)
        if not np.isfinite(atlas).all():
            raise ValueError(f"bake of variant {name!r} produced non-finite radiance")
        return BakeResult(atlas, time.perf_counter() - t0, stats["rays"], stats["texels"], False,
                          time.process_time() - c0)

    def show(self, scene, name: str) -> BakeResult:
        """Bake (or fetch) variant ``name``, write its atlas into ``scene.model`` and shade the
        geoms outside the atlas at the model's default state."""
        res = self.bake(scene, name)
        show_atlas(scene.model, res.atlas)
        if self.dynamic is not None and len(self.dynamic.geoms):
            data = mujoco.MjData(scene.model)
            mujoco.mj_kinematics(scene.model, data)
            self.shade_dynamic(scene, data)
        return res

    def shade_dynamic(self, scene, data: mujoco.MjData) -> bool:
        """Re-shade the geoms outside the atlas (robot, ground features, moved bodies) at their
        poses in ``data`` from the shown variant's atlas (see :mod:`sim.light.dynamic`); cheap
        when nothing moved. Returns whether colours were recomputed."""
        if self.dynamic is None or not len(self.dynamic.geoms) or scene.variant not in self.atlases:
            return False
        if self._shade_src is None or self._shade_src[0] != scene.variant:
            lay = self.layout
            if self._texel_pos is None:
                self._texel_pos = extract_surfaces(scene.model, data, lay).pos
            atlas = self.atlases[scene.variant].atlas
            rad = atlas[lay.texel_xy[:, 1], lay.texel_xy[:, 0]].astype(np.float64)
            surfaces = self.emitters(scene, scene.variant).surfaces
            mats = np.array([m in surfaces for m in lay.mesh_material])
            keep = ~mats[lay.mesh[lay.texel_chart]]
            self._shade_src = (scene.variant, self._texel_pos[keep], rad[keep])
        name, pos, rad = self._shade_src
        return self.dynamic.shade(scene.model, data, pos, rad, source=name)
