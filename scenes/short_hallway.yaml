# Short Hallway (paper 000, training): a short, narrow entrance hall at home: doors, a shoe
# cabinet, coat rack shelf, a mirror-like board, a ceiling light and a small window.
name: short-hallway
title: Short Hallway
description: Short narrow hall with several doors, shoe cabinet, shelf, small window.
seed: 91
room:
  size: [5.0, 1.9]
  height: 2.5
  wall: {color: [0.9, 0.87, 0.8]}
  floor: {color: [0.6, 0.58, 0.55], color2: [0.5, 0.48, 0.46], texture: checker, repeat: [2.5, 2.5]}
  ceiling: {color: [0.96, 0.96, 0.95]}
capture_area: [1.5, 3.5, 0.6, 1.3]
doors:
  - {wall: west, offset: 0.95, color: [0.45, 0.3, 0.2]}
  - {wall: north, offset: 1.0, color: [0.95, 0.95, 0.93]}
  - {wall: north, offset: 3.9, color: [0.95, 0.95, 0.93]}
  - {wall: south, offset: 2.6, color: [0.95, 0.95, 0.93]}
windows: [{wall: east, offset: 0.95, width: 0.8, height: 1.0, sill: 1.1}]
lights:
  ceiling: [[1.5, 0.95], [3.6, 0.95]]
  panel: [0.35, 0.35]
  intensity: 0.6
furniture:
  - {type: cabinet, pose: [1.1, 0.2, 180], params: {size: [1.0, 0.38, 0.9], material: white, door_material: white, shelves: 1}}
  - {type: shelf, pose: [4.1, 0.18, 180], params: {size: [0.8, 0.34, 1.8]}}
  - {type: whiteboard, pose: [2.4, 1.88, 0], params: {size: [0.6, 1.0], bottom: 0.9}}
  - {type: plant, pose: [4.7, 1.6, 0], params: {height: 0.9}}
clutter: {count: 1, extra: 3, seed: 19, types: [bag, box]}
variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, shutters, night,
           cabinets-open, clutter-added, threshold, bump]
