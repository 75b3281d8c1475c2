"""panonav image producers: scenes to MuJoCo worlds, robot and rig, cameras, rendering."""
