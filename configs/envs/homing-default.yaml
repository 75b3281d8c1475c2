# panonav/Homing-v0 defaults (sim.envs.config.HomingConfig): constant illumination.
env: homing
scene: computer-lab
snapshot_variant: lights-on
current_variant: lights-on
start_radius: [0.5, 2.0]     # m from home
success_radius: 0.15         # m
control_period: 0.1          # s of physics per env step
max_steps: 400
format: pano288
