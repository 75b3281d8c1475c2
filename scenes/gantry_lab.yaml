# Gantry Lab (paper 000, test): the lab of the capture gantry: an aluminium gantry frame spans the
# 1.75 m x 2.7 m capture area; lab tables, racks, cabinets and chairs stand around it.
name: gantry-lab
title: Gantry Lab
description: Lab with a gantry frame over the capture area, lab tables, racks, cabinets, chairs.
seed: 111
room:
  size: [7.0, 6.0]
  height: 3.0
  wall: {color: [0.86, 0.86, 0.84]}
  floor: {color: [0.35, 0.37, 0.4], color2: [0.3, 0.32, 0.35], texture: checker, repeat: [2.0, 2.0]}
  ceiling: {color: [0.92, 0.92, 0.9], texture: checker, color2: [0.85, 0.85, 0.83], repeat: [1.6, 1.6]}
capture_area: [2.625, 4.375, 1.65, 4.35]
doors: [{wall: west, offset: 0.9, width: 1.1, color: [0.4, 0.45, 0.5]}]
windows:
  - {wall: east, offset: 2.0, width: 1.8, height: 1.4}
  - {wall: east, offset: 4.4, width: 1.6, height: 1.4}
lights:
  ceiling: [[1.8, 1.8], [5.2, 1.8], [1.8, 4.4], [5.2, 4.4]]
  panel: [2.0, 0.3]
  lamps: [[0.7, 5.3, 1.3]]
furniture:
  - {type: gantry, pose: [3.5, 3.0, 0], params: {size: [2.4, 3.4, 2.3]}}
  - {type: lab_table, pose: [0.45, 3.2, 90], params: {size: [1.8, 0.8, 0.9], equipment: 3}}
  - {type: lab_table, pose: [3.5, 5.6, 0], params: {size: [2.0, 0.8, 0.9], equipment: 2}}
  - {type: rack, pose: [5.6, 5.68, 0]}
  - {type: rack, pose: [6.25, 5.68, 0]}
  - {type: cabinet, pose: [3.2, 0.24, 180], params: {size: [0.9, 0.45, 1.9], material: metal, door_material: metal, shelves: 3}}
  - {type: cabinet, pose: [4.2, 0.24, 180], params: {size: [0.9, 0.45, 1.1]}}
  - {type: desk, pose: [6.55, 1.0, -90], params: {monitors: 2, chair: true, screen_on: true}}
  - {type: chair, pose: [1.2, 3.6, -90]}
  - {type: chair, pose: [3.0, 5.0, 0]}
  - {type: shelf, pose: [0.22, 5.2, 90], params: {size: [1.2, 0.4, 2.0], boxes: true, material: metal}}
clutter: {count: 2, extra: 4, seed: 23, types: [box, crate, bin]}
variants:
  - lights-on
  - lights-off
  - lights-near
  - lights-far
  - cloudy
  - sunny
  - rainy
  - shutters
  - point-lights
  - night
  - chairs-moved
  - chair-moved
  - cabinets-open
  - clutter-added
  - {name: rearranged, base: lights-on, chairs: {count: 0, offset: [0.3, -0.3], yaw_deg: 40}, cabinets_open_deg: 70, clutter: true, description: "chairs moved, cabinets open and clutter added together"}
  - ramp
  - threshold
  - bump
