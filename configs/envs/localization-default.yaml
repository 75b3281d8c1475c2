# panonav/Localization-v0 defaults (sim.envs.config.LocalizationConfig): a 0.5 m grid over the
# capture area in daylight with the lights on, the robot driving under the same variant.
env: localization
scene: computer-lab
map_variant: lights-on
current_variant: lights-on
map_spacing: 0.5
max_steps: 200
