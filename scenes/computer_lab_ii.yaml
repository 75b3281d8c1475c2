# Computer Lab II (paper 000, test): the computer lab captured in a different area with changed
# furniture: dual-monitor desks in rows, a projection screen, cabinets; 1.75 m x 2.7 m area.
name: computer-lab-ii
title: Computer Lab II
description: "Computer lab, different area and furniture: dual-monitor desk rows, screen, cabinets."
seed: 121
room:
  size: [9.0, 7.0]
  height: 3.0
  wall: {color: [0.84, 0.86, 0.88]}
  floor: {color: [0.35, 0.4, 0.48], color2: [0.3, 0.35, 0.42], texture: checker, repeat: [2.0, 2.0]}
  ceiling: {color: [0.93, 0.93, 0.9], texture: checker, color2: [0.86, 0.86, 0.84], repeat: [1.6, 1.6]}
capture_area: [5.2, 6.95, 2.0, 4.7]
doors: [{wall: south, offset: 1.0, width: 1.0}, {wall: north, offset: 8.2}]
windows:
  - {wall: east, offset: 1.8, width: 1.8}
  - {wall: east, offset: 4.6, width: 1.8}
lights:
  ceiling: [[2.0, 2.0], [6.2, 2.0], [2.0, 5.0], [6.2, 5.0]]
  panel: [2.4, 0.3]
  projector: {pos: [3.0, 3.5, 2.85], target: [0.06, 3.5, 1.6]}
  lamps: [[8.6, 6.6, 1.2]]
furniture:
  - {type: desk, pose: [2.2, 1.2, 0], params: {size: [1.6, 0.8, 0.74], monitors: 2, chair: true, panels: true}, repeat: {count: 2, step: [1.7, 0]}}
  - {type: desk, pose: [2.2, 3.0, 0], params: {size: [1.6, 0.8, 0.74], monitors: 2, chair: true, panels: true, screen_on: true}, repeat: {count: 2, step: [1.7, 0]}}
  - {type: desk, pose: [2.2, 5.6, 180], params: {size: [1.6, 0.8, 0.74], monitors: 2, chair: true, panels: true}, repeat: {count: 2, step: [1.7, 0]}}
  - {type: desk, pose: [8.6, 6.0, -90], params: {monitors: 1, chair: true}}
  - {type: projection_screen, pose: [0.06, 3.5, 90], params: {size: [2.4, 1.7], top: 2.75}}
  - {type: cabinet, pose: [6.0, 0.24, 180], params: {size: [1.0, 0.45, 1.1]}}
  - {type: cabinet, pose: [7.1, 0.24, 180], params: {size: [1.0, 0.45, 1.1]}}
  - {type: shelf, pose: [5.5, 6.79, 0], params: {size: [1.2, 0.4, 1.9]}}
  - {type: plant, pose: [8.6, 0.5, 0], params: {height: 1.3}}
  - {type: whiteboard, pose: [4.1, 6.98, 0], params: {size: [1.4, 1.0]}}
clutter: {count: 2, extra: 4, seed: 25, types: [bag, bin, box]}
variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, morning, shutters,
           curtains, projector, point-lights, night, chairs-moved, chair-moved, cabinets-open, clutter-added,
           ramp, threshold, carpet, bump]
