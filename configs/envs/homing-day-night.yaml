# Homing across a day/night change: snapshot in daylight (OfficeD), current views at night
# under fluorescent light (OfficeN).
env: homing
scene: office
snapshot_variant: day
current_variant: night
start_radius: [0.5, 2.0]
