"""Simple shading of geometry outside the atlas (robot, ground features, anything not merged).

Such geoms get the emission-only material :data:`sim.light.atlas.DYNAMIC_MATERIAL` and a geom rgba
holding the log code of ``albedo * L_near``, where ``L_near`` is the mean baked radiance of the
:data:`NEAREST` non-emissive texels nearest to the geom's centre: a diffuse surface in surroundings
of radiance L receives E = pi L, so it leaves albedo * L. No shadows, no orientation: a direct-light
stand-in that follows the geom as it moves: :meth:`DynamicShading.shade` with the current data
(the environments call it through :meth:`sim.light.bake.BakedLighting.shade_dynamic` before every
rendered view; the k-d tree of the texels is built once per variant, and the colours are
recomputed only when a geom moved or the variant changed, so a view depends on the current state
alone).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial import cKDTree

from sim.light.atlas import DYNAMIC_MATERIAL, Layout
from sim.light.display import DECODE, encode

NEAREST = 32


@dataclass
class DynamicShading:
    """Geoms shaded from the atlas: ids ``geoms`` and their rgb ``albedo`` [n, 3]."""

    geoms: np.ndarray
    albedo: np.ndarray
    _tree: cKDTree | None = None
    _source: object = None
    _at: np.ndarray | None = None

    @staticmethod
    def of(model: mujoco.MjModel, lay: Layout) -> DynamicShading:
        """Visible (groups 0-2), opaque geoms of ``model`` that are not atlas meshes; gives them the
        dynamic material (their albedo is the material's, else the geom's, rgb)."""
        mat = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, DYNAMIC_MATERIAL)
        atlas = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in lay.mesh_names}
        ids, albedo = [], []
        for g in range(model.ngeom):
            if g in atlas or model.geom_group[g] > 2 or model.geom_rgba[g, 3] < 1.0:
                continue
            m = int(model.geom_matid[g])
            default = np.allclose(model.geom_rgba[g], [0.5, 0.5, 0.5, 1.0])
            rgb = model.mat_rgba[m, :3] if m >= 0 and default else model.geom_rgba[g, :3]
            if m >= 0 and model.mat_rgba[m, 3] < 1.0:
                continue
            ids.append(g)
            albedo.append(np.clip(rgb, 0.0, 1.0))
            model.geom_matid[g] = mat
        rgb = np.array(albedo, dtype=np.float64).reshape(-1, 3)
        return DynamicShading(np.array(ids, dtype=np.int64), rgb)

    def shade(self, model: mujoco.MjModel, data: mujoco.MjData, pos: np.ndarray,
              radiance: np.ndarray, source: object = None) -> bool:
        """Set the geoms' rgba from texel positions ``pos`` [N, 3] (m) and their non-emissive baked
        ``radiance`` [N, 3] at the geom positions in ``data`` (after kinematics).

        ``source``: a key of (pos, radiance) (e.g. the variant name). With the same key as the
        last call the texel tree is reused, and nothing is recomputed unless a geom moved.
        Returns whether the colours were recomputed."""
        if not len(self.geoms):
            return False
        xpos = np.array(data.geom_xpos[self.geoms])
        same = source is not None and source == self._source and self._tree is not None
        if same and self._at is not None and np.array_equal(xpos, self._at):
            return False
        if not same:
            self._tree, self._source = cKDTree(pos), source
        _, near = self._tree.query(xpos, k=min(NEAREST, len(pos)))
        lum = radiance[np.atleast_2d(near)].mean(axis=1)
        code = encode(self.albedo * lum)
        model.geom_rgba[self.geoms, :3] = code.astype(np.float64) / 255.0
        model.geom_rgba[self.geoms, 3] = 1.0
        self._at = xpos
        return True


def decoded(code_rgba: np.ndarray) -> np.ndarray:
    """Linear radiance a dynamic geom with rgba ``code_rgba`` shows (for checks)."""
    return DECODE[np.round(np.asarray(code_rgba)[..., :3] * 255).astype(np.uint8)]
