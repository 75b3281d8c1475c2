# Robotics Lab (paper 000, validation): a robotics laboratory: lab tables with instruments,
# an industrial robot arm, instrument racks, shelves and cabinets, a whiteboard, windows.
name: robotics-lab
title: Robotics Lab
description: Robotics lab with lab tables and instruments, robot arm, racks, shelves, whiteboard.
seed: 101
room:
  size: [8.0, 6.5]
  height: 3.0
  wall: {color: [0.84, 0.86, 0.86]}
  floor: {color: [0.4, 0.45, 0.42], texture: noise}
  ceiling: {color: [0.92, 0.92, 0.9], texture: checker, color2: [0.85, 0.85, 0.83], repeat: [1.6, 1.6]}
capture_area: [2.4, 5.6, 2.2, 4.4]
doors: [{wall: south, offset: 7.0, width: 1.2, color: [0.4, 0.45, 0.5]}]
windows:
  - {wall: north, offset: 2.0, width: 2.0, height: 1.4}
  - {wall: north, offset: 5.5, width: 2.0, height: 1.4}
lights:
  ceiling: [[2.0, 1.8], [6.0, 1.8], [2.0, 4.7], [6.0, 4.7]]
  panel: [2.4, 0.3]
  lamps: [[1.0, 0.8, 1.3]]
furniture:
  - {type: lab_table, pose: [1.2, 0.5, 180], params: {size: [1.8, 0.8, 0.9], equipment: 3}}
  - {type: lab_table, pose: [3.2, 0.5, 180], params: {size: [1.8, 0.8, 0.9], equipment: 2}}
  - {type: rack, pose: [4.7, 0.32, 180]}
  - {type: rack, pose: [5.35, 0.32, 180]}
  - {type: robot_arm, pose: [6.8, 3.2, 180], params: {height: 0.7}}
  - {type: lab_table, pose: [0.45, 3.3, 90], params: {size: [1.6, 0.8, 0.9], equipment: 2}}
  - {type: shelf, pose: [0.22, 5.5, 90], params: {size: [1.4, 0.4, 2.0], boxes: true, material: metal}}
  - {type: cabinet, pose: [2.6, 6.27, 0], params: {size: [0.9, 0.45, 1.9], material: metal, door_material: metal, shelves: 3}}
  - {type: whiteboard, pose: [7.98, 5.0, -90], params: {size: [1.8, 1.1]}}
  - {type: stool, pose: [1.6, 1.3, 0]}
  - {type: stool, pose: [3.4, 1.3, 0]}
  - {type: chair, pose: [1.2, 3.0, -90]}
  - {type: crates, pose: [7.4, 0.5, 0], params: {count: 2}}
clutter: {count: 3, extra: 4, seed: 21, types: [box, crate, bin]}
variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, morning, shutters,
           curtains, point-lights, night, chairs-moved, chair-moved, cabinets-open, clutter-added, ramp, threshold, bump]
