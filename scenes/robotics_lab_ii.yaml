# Robotics Lab II (paper 000, validation): the robotics lab with the capture area moved closer to
# surrounding objects: lab tables, robot arm, racks and cabinets right next to the 1.75 x 2.7 m area.
name: robotics-lab-ii
title: Robotics Lab II
description: Robotics lab, capture area close to lab tables, robot arm, racks, cabinets.
seed: 131
room:
  size: [8.0, 6.5]
  height: 3.0
  wall: {color: [0.82, 0.85, 0.86]}
  floor: {color: [0.42, 0.46, 0.43], texture: noise}
  ceiling: {color: [0.92, 0.92, 0.9], texture: checker, color2: [0.85, 0.85, 0.83], repeat: [1.6, 1.6]}
capture_area: [1.3, 3.05, 1.3, 4.0]
doors: [{wall: south, offset: 7.0, width: 1.2, color: [0.4, 0.45, 0.5]}]
windows:
  - {wall: north, offset: 2.0, width: 2.0, height: 1.4}
  - {wall: north, offset: 5.5, width: 2.0, height: 1.4}
lights:
  ceiling: [[2.0, 1.8], [6.0, 1.8], [2.0, 4.7], [6.0, 4.7]]
  panel: [2.4, 0.3]
  lamps: [[3.8, 2.6, 1.3]]
furniture:
  - {type: lab_table, pose: [0.45, 2.6, 90], params: {size: [2.2, 0.8, 0.9], equipment: 3}}
  - {type: lab_table, pose: [2.2, 0.5, 180], params: {size: [1.8, 0.8, 0.9], equipment: 2}}
  - {type: robot_arm, pose: [3.9, 2.6, 180], params: {height: 0.7}}
  - {type: lab_table, pose: [3.9, 4.3, -90], params: {size: [1.2, 0.7, 0.9], equipment: 1}}
  - {type: rack, pose: [2.3, 4.7, 0]}
  - {type: cabinet, pose: [1.1, 4.65, 0], params: {size: [0.9, 0.45, 1.2]}}
  - {type: rack, pose: [4.7, 0.32, 180]}
  - {type: rack, pose: [5.35, 0.32, 180]}
  - {type: shelf, pose: [7.78, 3.0, -90], params: {size: [1.4, 0.4, 2.0], boxes: true, material: metal}}
  - {type: cabinet, pose: [6.5, 6.27, 0], params: {size: [0.9, 0.45, 1.9], material: metal, door_material: metal, shelves: 3}}
  - {type: whiteboard, pose: [0.02, 5.3, 90], params: {size: [1.6, 1.1]}}
  - {type: stool, pose: [3.3, 3.5, 0]}
  - {type: chair, pose: [1.2, 1.2, 200]}
  - {type: stool, pose: [2.6, 1.25, 0]}
clutter: {count: 2, extra: 4, seed: 27, types: [box, crate, bin]}
variants:
  - lights-on
  - lights-off
  - lights-near
  - lights-far
  - sunny
  - cloudy
  - rainy
  - shutters
  - point-lights
  - night
  - chairs-moved
  - chair-moved
  - cabinets-open
  - clutter-added
  - {name: rearranged, base: lights-on, chairs: {count: 0, offset: [0.25, 0.3], yaw_deg: -35}, cabinets_open_deg: 75, clutter: true, description: "chairs moved, cabinets open and clutter added together"}
  - ramp
  - threshold
  - bump
