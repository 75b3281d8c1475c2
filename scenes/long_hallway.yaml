# Long Hallway (paper 000, training): a long, narrow university corridor with office doors on
# both sides, notice boards, a bench, ceiling lights in a row and a window at the far end.
name: long-hallway
title: Long Hallway
description: Long narrow corridor with doors on both sides and a window at the end.
seed: 71
room:
  size: [14.0, 2.2]
  height: 2.8
  wall: {color: [0.88, 0.87, 0.82]}
  floor: {color: [0.55, 0.52, 0.5], color2: [0.48, 0.46, 0.44], texture: checker, repeat: [1.5, 1.5]}
  ceiling: {color: [0.93, 0.93, 0.92], texture: checker, color2: [0.86, 0.86, 0.85], repeat: [1.6, 1.6]}
capture_area: [5.0, 9.0, 0.6, 1.6]
doors:
  - {wall: north, offset: 1.5}
  - {wall: north, offset: 4.5, color: [0.35, 0.4, 0.5]}
  - {wall: north, offset: 8.0}
  - {wall: north, offset: 11.5, color: [0.35, 0.4, 0.5]}
  - {wall: south, offset: 3.0, color: [0.35, 0.4, 0.5]}
  - {wall: south, offset: 6.8}
  - {wall: south, offset: 10.2}
  - {wall: west, offset: 1.1, width: 1.2, color: [0.7, 0.72, 0.7]}
windows: [{wall: east, offset: 1.1, width: 1.3, height: 1.6, sill: 0.8}]
lights:
  ceiling: [[1.8, 1.1], [5.3, 1.1], [8.8, 1.1], [12.3, 1.1]]
  panel: [1.2, 0.25]
furniture:
  - {type: whiteboard, pose: [6.0, 2.18, 0], params: {size: [1.2, 0.9], bottom: 1.1}}
  - {type: whiteboard, pose: [9.2, 0.02, 180], params: {size: [1.0, 0.8], bottom: 1.2}}
  - {type: table, pose: [12.9, 0.3, 0], params: {size: [1.2, 0.4, 0.45], material: wood}}
  - {type: cabinet, pose: [5.4, 0.2, 180], params: {size: [0.8, 0.4, 1.0], material: metal, door_material: metal}}
  - {type: plant, pose: [13.7, 1.9, 0], params: {height: 1.2}}
  - {type: radiator, pose: [13.93, 1.1, -90], params: {size: [1.0, 0.5]}}
  - {type: chair, pose: [2.3, 0.35, 0], params: {office: false, material: plastic}}
clutter: {count: 1, extra: 3, seed: 15, types: [bin, box]}
variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, morning, shutters, night,
           cabinets-open, clutter-added, threshold, bump]
