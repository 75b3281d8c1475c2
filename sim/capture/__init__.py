"""Grid dataset capture: spec (YAML) -> plan (jobs) -> rendering engine -> files on disk.

Modules: :mod:`~sim.capture.spec` (schema, presets), :mod:`~sim.capture.plan` (deterministic
job list), :mod:`~sim.capture.writer` (atomic writes; the on-disk format), :mod:`~sim.capture.worker`
(scenes and rendering in a worker), :mod:`~sim.capture.engine` (process pool),
:mod:`~sim.capture.ray_engine` (Ray), :mod:`~sim.capture.verify` (info, verify) and
:mod:`~sim.capture.cli` (the ``panonav dataset`` commands). Nothing heavy is imported here.
"""
