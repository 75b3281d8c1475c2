"""World building: declarative scene specs (``scenes/*.yaml``) to compiled MuJoCo models.

``build_scene(name_or_path, seed=None, *, variant=None, ground=None, robot=None)`` returns a
:class:`Scene` (model, variants, extent, default pose, camera rig, ``apply_variant``,
``is_free``, ``set_rig_pose``). ``load_spec`` validates a spec without building it.
"""

from sim.world.builder import MAX_TILT_DEG, RIG_HEIGHT, Footprint, Scene, build_scene
from sim.world.spec import SceneSpec, load_spec, validate
from sim.world.variants import needs_rebuild

__all__ = [
    "MAX_TILT_DEG",
    "RIG_HEIGHT",
    "Footprint",
    "Scene",
    "SceneSpec",
    "build_scene",
    "load_spec",
    "needs_rebuild",
    "validate",
]
