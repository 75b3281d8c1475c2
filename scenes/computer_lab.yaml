# Computer Lab (paper 000, training): a university computer lab with rows of desks, monitors and
# office chairs, a whiteboard and a projection screen; windows on the north wall.
name: computer-lab
title: Computer Lab
description: Rows of desks with monitors and office chairs, whiteboard, projector screen, windows north.
seed: 11
room:
  size: [9.0, 7.0]
  height: 3.0
  wall: {color: [0.86, 0.85, 0.8]}
  floor: {color: [0.42, 0.44, 0.47], color2: [0.36, 0.38, 0.41], texture: checker, repeat: [2.0, 2.0]}
  ceiling: {color: [0.93, 0.93, 0.9], texture: checker, color2: [0.86, 0.86, 0.84], repeat: [1.6, 1.6]}
capture_area: [2.6, 6.4, 2.4, 4.6]
doors:
  - {wall: south, offset: 8.0, width: 1.0}
  - {wall: west, offset: 6.2}
windows:
  - {wall: north, offset: 2.0, width: 1.8}
  - {wall: north, offset: 4.6, width: 1.8}
  - {wall: north, offset: 7.2, width: 1.8}
lights:
  ceiling: [[2.5, 2.0], [6.5, 2.0], [2.5, 5.0], [6.5, 5.0]]
  panel: [2.4, 0.3]
  projector: {pos: [5.5, 3.5, 2.85], target: [8.9, 3.5, 1.6]}
  lamps: [[0.8, 3.5, 1.2]]
furniture:
  - {type: desk, pose: [1.4, 1.1, 0], params: {chair: true, monitors: 1}, repeat: {count: 4, step: [1.5, 0]}}
  - {type: desk, pose: [1.4, 5.9, 180], params: {chair: true, monitors: 1, screen_on: true}, repeat: {count: 4, step: [1.5, 0]}}
  - {type: whiteboard, pose: [0.04, 3.5, 90], params: {size: [2.4, 1.2]}}
  - {type: projection_screen, pose: [8.94, 3.5, -90], params: {size: [2.2, 1.6], top: 2.7}}
  - {type: cabinet, pose: [7.3, 0.24, 180], params: {size: [0.9, 0.45, 1.1]}}
  - {type: shelf, pose: [0.6, 6.79, 0], params: {size: [1.0, 0.4, 1.9]}}
  - {type: plant, pose: [8.5, 6.5, 0], params: {height: 1.2}}
  - {type: radiator, pose: [2.0, 6.93, 0]}
  - {type: radiator, pose: [4.6, 6.93, 0]}
  - {type: radiator, pose: [7.2, 6.93, 0]}
clutter: {count: 3, extra: 4, seed: 3, types: [box, bin, bag]}
variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, morning, shutters,
           curtains, projector, point-lights, night, chairs-moved, chair-moved, cabinets-open,
           clutter-added, ramp, threshold, carpet, bump]
