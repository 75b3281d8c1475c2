# Small Living Room (paper 000, training): a compact living room: sofa facing a TV, coffee table
# on a rug, an armchair, a bookshelf, plants, one window with curtains.
name: small-living-room
title: Small Living Room
description: Compact living room with sofa, TV, coffee table, rug, armchair, shelf, plants.
seed: 81
room:
  size: [4.6, 4.0]
  height: 2.5
  wall: {color: [0.9, 0.85, 0.78]}
  floor: {color: [0.62, 0.48, 0.34], texture: gradient, color2: [0.52, 0.38, 0.26], repeat: [4.0, 1.0]}
  ceiling: {color: [0.97, 0.97, 0.96]}
capture_area: [1.3, 3.3, 0.8, 1.9]
doors: [{wall: south, offset: 0.7, color: [0.95, 0.95, 0.93]}]
windows: [{wall: north, offset: 2.6, width: 1.6, height: 1.4, sill: 0.7}]
lights:
  ceiling: [[2.3, 2.0]]
  panel: [0.5, 0.5]
  intensity: 0.6
  lamps: [[4.2, 3.6, 1.5]]
furniture:
  - {type: tv, pose: [2.3, 0.25, 180], params: {size: [1.1, 0.65]}}
  - {type: sofa, pose: [2.3, 3.45, 0], params: {size: [2.0, 0.9, 0.85]}}
  - {type: rug, pose: [2.3, 2.2, 0], params: {size: [2.0, 1.5]}}
  - {type: table, pose: [2.3, 2.6, 0], params: {size: [1.0, 0.5, 0.42]}}
  - {type: sofa, pose: [0.5, 1.8, 90], params: {size: [0.9, 0.85, 0.8], material: fabric2}}
  - {type: shelf, pose: [4.4, 1.7, -90], params: {size: [1.0, 0.35, 1.8]}}
  - {type: plant, pose: [4.25, 0.35, 0], params: {height: 1.2}}
  - {type: plant, pose: [0.35, 3.65, 0], params: {height: 0.9}}
  - {type: floor_lamp, pose: [4.2, 3.6, 0]}
clutter: {count: 1, extra: 3, seed: 17, types: [ball, bag, plant]}
variants: [lights-on, lights-off, sunny, cloudy, rainy, morning, curtains, shutters, point-lights, night,
           clutter-added, carpet, threshold]
