"""panonav image producers: scenes to MuJoCo worlds, robot and rig, cameras, rendering."""

import sim.envs.registration  # noqa: F401  (registers panonav/Homing-v0 and panonav/Localization-v0)
