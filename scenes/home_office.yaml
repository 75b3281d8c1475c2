# Home Office (paper 000, training): a small study at home: wooden desk with monitor and chair
# by the window, bookshelf, sofa bed, plants, a rug and a floor lamp.
name: home-office
title: Home Office
description: Study at home with desk, monitor, bookshelf, sofa, rug, plants.
seed: 51
room:
  size: [4.2, 3.6]
  height: 2.5
  wall: {color: [0.85, 0.88, 0.8]}
  floor: {color: [0.66, 0.5, 0.34], texture: gradient, color2: [0.56, 0.4, 0.26], repeat: [4.0, 1.0]}
  ceiling: {color: [0.96, 0.96, 0.95]}
capture_area: [1.2, 3.0, 1.0, 2.4]
doors: [{wall: south, offset: 3.5, color: [0.95, 0.95, 0.93]}]
windows: [{wall: north, offset: 1.3, width: 1.4, height: 1.3, sill: 0.85}]
lights:
  ceiling: [[2.1, 1.8]]
  panel: [0.5, 0.5]
  intensity: 0.6
  lamps: [[3.9, 3.3, 1.5], [0.5, 3.1, 1.0]]
furniture:
  - {type: desk, pose: [1.3, 3.22, 0], params: {size: [1.3, 0.7, 0.74], chair: true, pc: false, screen_on: true}}
  - {type: shelf, pose: [0.22, 1.3, 90], params: {size: [1.2, 0.35, 2.0]}}
  - {type: sofa, pose: [3.75, 1.5, -90], params: {size: [1.8, 0.85, 0.8]}}
  - {type: rug, pose: [2.3, 1.6, 0], params: {size: [1.6, 1.2]}}
  - {type: plant, pose: [2.5, 3.3, 0], params: {height: 0.8}}
  - {type: plant, pose: [0.35, 0.35, 0], params: {height: 1.4}}
  - {type: floor_lamp, pose: [3.9, 3.3, 0]}
  - {type: cabinet, pose: [1.6, 0.22, 180], params: {size: [0.9, 0.42, 0.8], material: wood, door_material: wood, shelves: 1}}
clutter: {count: 1, extra: 3, seed: 11, types: [bag, ball, box]}
variants: [lights-on, lights-off, sunny, cloudy, rainy, morning, curtains, shutters, point-lights,
           night, chair-moved, cabinets-open, clutter-added, carpet, threshold]
