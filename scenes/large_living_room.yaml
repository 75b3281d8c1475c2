# Large Living Room (paper 000, training): sofas around a coffee table on a rug facing a TV,
# a dining table with chairs, shelves, plants, floor lamp, large windows.
name: large-living-room
title: Large Living Room
description: Big living room with sofas, coffee table, TV, rug, dining table, shelves, plants.
seed: 61
room:
  size: [8.0, 6.0]
  height: 2.7
  wall: {color: [0.92, 0.88, 0.8]}
  floor: {color: [0.6, 0.45, 0.3], texture: gradient, color2: [0.5, 0.36, 0.22], repeat: [5.0, 1.0]}
  ceiling: {color: [0.97, 0.97, 0.96]}
capture_area: [4.3, 7.3, 0.9, 3.2]
doors: [{wall: west, offset: 1.0, color: [0.95, 0.95, 0.93]}, {wall: east, offset: 5.0, color: [0.95, 0.95, 0.93]}]
windows:
  - {wall: north, offset: 2.0, width: 2.0, height: 1.7, sill: 0.5}
  - {wall: north, offset: 5.5, width: 2.0, height: 1.7, sill: 0.5}
  - {wall: south, offset: 6.4, width: 1.4, height: 1.4, sill: 0.8}
lights:
  ceiling: [[2.5, 3.0], [6.0, 3.0]]
  panel: [0.6, 0.6]
  intensity: 0.55
  lamps: [[0.6, 5.4, 1.5], [7.4, 0.6, 1.0]]
furniture:
  - {type: tv, pose: [1.2, 3.0, 90], params: {size: [1.4, 0.8]}}
  - {type: sofa, pose: [3.4, 3.0, -90], params: {size: [2.4, 0.95, 0.85]}}
  - {type: sofa, pose: [2.2, 1.4, 0], params: {size: [1.6, 0.9, 0.85], material: fabric2}}
  - {type: rug, pose: [2.3, 3.0, 0], params: {size: [1.8, 2.4]}}
  - {type: table, pose: [2.2, 3.0, 0], params: {size: [0.6, 1.1, 0.42]}}
  - {type: table, pose: [6.2, 4.7, 0], params: {size: [1.6, 0.9, 0.75]}}
  - {type: chair, pose: [5.75, 3.95, 0], params: {office: false, material: wood}}
  - {type: chair, pose: [6.65, 3.95, 0], params: {office: false, material: wood}}
  - {type: chair, pose: [5.75, 5.45, 180], params: {office: false, material: wood}}
  - {type: chair, pose: [6.65, 5.45, 180], params: {office: false, material: wood}}
  - {type: shelf, pose: [7.8, 1.8, -90], params: {size: [1.6, 0.38, 2.0]}}
  - {type: cabinet, pose: [4.2, 0.23, 180], params: {size: [1.6, 0.45, 0.8], doors: 2, material: wood, door_material: wood}}
  - {type: plant, pose: [0.4, 5.6, 0], params: {height: 1.5}}
  - {type: plant, pose: [7.6, 5.6, 0], params: {height: 1.1}}
  - {type: floor_lamp, pose: [0.6, 5.0, 0]}
clutter: {count: 2, extra: 4, seed: 13, types: [ball, bag, plant, box]}
variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, morning, shutters,
           curtains, point-lights, night, chairs-moved, chair-moved, cabinets-open, clutter-added, carpet, bump]
