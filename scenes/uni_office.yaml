# Uni Office (paper 000, training): a two-person university office: desks with monitors and
# office chairs against the walls, file cabinets and shelves, a whiteboard, one window.
name: uni-office
title: Uni Office
description: Two-person university office with desks, monitors, chairs, cabinets, shelves, whiteboard.
seed: 21
room:
  size: [5.0, 4.2]
  height: 2.9
  wall: {color: [0.9, 0.88, 0.82]}
  floor: {color: [0.5, 0.36, 0.3], texture: noise}
  ceiling: {color: [0.95, 0.95, 0.93], texture: checker, color2: [0.88, 0.88, 0.86], repeat: [1.6, 1.6]}
capture_area: [1.5, 3.5, 1.4, 2.8]
doors: [{wall: south, offset: 0.8}]
windows: [{wall: north, offset: 2.5, width: 2.2, height: 1.4, sill: 0.85}]
lights:
  ceiling: [[1.5, 2.1], [3.5, 2.1]]
  panel: [1.2, 0.3]
  lamps: [[0.5, 3.5, 1.0]]
furniture:
  - {type: desk, pose: [0.38, 2.9, 90], params: {size: [1.6, 0.75, 0.74], monitors: 2, chair: true, screen_on: true}}
  - {type: desk, pose: [4.62, 2.2, -90], params: {size: [1.6, 0.75, 0.74], monitors: 1, chair: true}}
  - {type: cabinet, pose: [2.2, 0.23, 180], params: {size: [0.8, 0.45, 1.2]}}
  - {type: cabinet, pose: [3.05, 0.23, 180], params: {size: [0.8, 0.45, 1.2], doors: 1}}
  - {type: shelf, pose: [4.4, 0.2, 180], params: {size: [1.0, 0.38, 2.0]}}
  - {type: whiteboard, pose: [0.02, 1.1, 90], params: {size: [1.4, 1.0]}}
  - {type: plant, pose: [4.6, 3.9, 0], params: {height: 0.9}}
  - {type: radiator, pose: [2.5, 4.13, 0], params: {size: [1.6, 0.55]}}
  - {type: floor_lamp, pose: [0.35, 3.85, 0]}
clutter: {count: 2, extra: 3, seed: 5, types: [bin, bag, box]}
variants: [lights-on, lights-off, lights-near, sunny, cloudy, rainy, morning, shutters, curtains,
           point-lights, night, chairs-moved, chair-moved, cabinets-open, clutter-added, threshold, carpet]
