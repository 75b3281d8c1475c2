# Blank Storage Room (paper 000, training): a windowless-looking storage room: metal shelves
# with cardboard boxes along the walls, stacked crates, bare ceiling lights, one small window.
name: blank-storage-room
title: Blank Storage Room
description: Storage room with shelves full of boxes and stacked crates.
seed: 41
room:
  size: [5.0, 3.8]
  height: 2.7
  wall: {color: [0.8, 0.8, 0.78], texture: noise}
  floor: {color: [0.5, 0.5, 0.48], texture: noise}
  ceiling: {color: [0.85, 0.85, 0.84]}
capture_area: [1.5, 3.5, 1.2, 2.6]
doors: [{wall: south, offset: 4.2, color: [0.45, 0.5, 0.55]}]
windows: [{wall: west, offset: 1.9, width: 0.9, height: 0.6, sill: 1.7}]
lights:
  ceiling: [[1.6, 1.9], [3.4, 1.9]]
  panel: [1.2, 0.12]
  lamps: [[4.6, 3.4, 2.0]]
furniture:
  - {type: shelf, pose: [0.75, 3.58, 0], params: {size: [1.4, 0.45, 2.1], boxes: true, material: metal, back: false}, repeat: {count: 3, step: [1.5, 0]}}
  - {type: shelf, pose: [4.76, 1.6, -90], params: {size: [1.6, 0.45, 2.1], boxes: true, material: metal, back: false}}
  - {type: shelf, pose: [1.6, 0.23, 180], params: {size: [2.0, 0.45, 1.6], boxes: true, material: metal}}
  - {type: crates, pose: [3.2, 0.5, 5], params: {count: 4}}
  - {type: cabinet, pose: [0.25, 0.9, 90], params: {size: [0.9, 0.5, 1.9], material: metal, door_material: metal}}
clutter: {count: 4, extra: 4, seed: 9, types: [box, crate, box, bin]}
variants: [lights-on, lights-off, lights-near, lights-far, cloudy, rainy, point-lights, night,
           cabinets-open, clutter-added, ramp, threshold]
