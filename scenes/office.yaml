# Office (paper 001, robot databases OfficeD/OfficeN): an office with north-east facing windows
# (no direct sunlight); OfficeD around noon by daylight, OfficeN at night under fluorescent light.
name: office
title: Office
description: Office with desks, monitors, chairs, cabinets, shelves, NE windows, fluorescent lights.
seed: 151
room:
  size: [6.0, 5.0]
  height: 2.8
  wall: {color: [0.9, 0.89, 0.84]}
  floor: {color: [0.4, 0.36, 0.4], texture: noise}
  ceiling: {color: [0.95, 0.95, 0.93], texture: checker, color2: [0.88, 0.88, 0.86], repeat: [1.6, 1.6]}
capture_area: [1.8, 4.2, 1.6, 3.4]
doors: [{wall: west, offset: 0.8}]
windows:
  - {wall: north, offset: 2.0, width: 1.8, height: 1.4}
  - {wall: east, offset: 3.0, width: 1.6, height: 1.4}
lights:
  ceiling: [[2.0, 1.7], [4.0, 1.7], [2.0, 3.4], [4.0, 3.4]]
  panel: [1.4, 0.25]
  intensity: 0.35
  lamps: [[5.5, 0.6, 1.0]]
furniture:
  - {type: desk, pose: [3.9, 4.62, 0], params: {monitors: 2, chair: true, screen_on: true}}
  - {type: desk, pose: [5.62, 1.0, -90], params: {monitors: 1, chair: true}}
  - {type: desk, pose: [0.38, 3.2, 90], params: {monitors: 1, chair: true}}
  - {type: cabinet, pose: [2.3, 0.23, 180], params: {size: [0.8, 0.45, 1.2]}}
  - {type: cabinet, pose: [3.15, 0.23, 180], params: {size: [0.8, 0.45, 1.2]}}
  - {type: shelf, pose: [4.3, 0.2, 180], params: {size: [1.0, 0.38, 2.0]}}
  - {type: table, pose: [1.0, 0.8, 0], params: {size: [0.9, 0.9, 0.74], round: true}}
  - {type: chair, pose: [0.9, 1.55, 200], params: {office: false, material: fabric2}}
  - {type: plant, pose: [0.4, 4.6, 0], params: {height: 1.3}}
  - {type: whiteboard, pose: [0.02, 1.9, 90], params: {size: [1.0, 0.9]}}
clutter: {count: 2, extra: 3, seed: 31, types: [bin, bag, box]}
variants:
  - {name: day, ceiling: none, daylight: cloudy, description: "OfficeD: around noon, daylight through NE windows (no direct sun)"}
  - {name: night, ceiling: all, daylight: none, description: "OfficeN: at night under fluorescent illumination"}
  - lights-near
  - rainy
  - point-lights
  - {name: dim-night, base: night, ceiling: none, night: true, description: "only one dim source"}
  - chairs-moved
  - cabinets-open
  - clutter-added
  - threshold
  - carpet
