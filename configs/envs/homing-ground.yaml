# Homing over ground features: the current world has a ramp 0.8 m east of home (the robot tilts
# physically while driving over it); the snapshot was taken on the flat floor.
env: homing
scene: computer-lab
snapshot_variant: lights-on
current_variant: ramp
start_radius: [0.5, 2.0]
