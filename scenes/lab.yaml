# Lab (paper 001, robot databases LabD/LabN): a typical lab facing an interior courtyard (no direct
# sun); LabD: daylight through the windows only; LabN: after sunset, two rows of overhead
# fluorescent lights. Capture grid 16 x 12 nodes at ~15 cm (2.4 m x 1.8 m), 4 headings.
name: lab
title: Lab
description: Typical lab with desks, lab tables, shelves; windows to a courtyard, two rows of fluorescent lights.
seed: 141
room:
  size: [7.5, 6.0]
  height: 2.9
  wall: {color: [0.87, 0.87, 0.84]}
  floor: {color: [0.45, 0.43, 0.4], color2: [0.4, 0.38, 0.36], texture: checker, repeat: [2.0, 2.0]}
  ceiling: {color: [0.93, 0.93, 0.91], texture: checker, color2: [0.86, 0.86, 0.84], repeat: [1.6, 1.6]}
capture_area: [2.55, 4.95, 2.1, 3.9]
doors: [{wall: south, offset: 6.6, width: 1.0}]
windows:
  - {wall: north, offset: 1.8, width: 2.0, height: 1.5}
  - {wall: north, offset: 4.6, width: 2.0, height: 1.5}
lights:
  ceiling: [[2.3, 2.0], [5.3, 2.0], [2.3, 4.0], [5.3, 4.0]]
  panel: [2.6, 0.25]
  intensity: 0.4
furniture:
  - {type: desk, pose: [0.4, 1.6, 90], params: {monitors: 2, chair: true, screen_on: true}}
  - {type: desk, pose: [0.4, 3.2, 90], params: {monitors: 1, chair: true}}
  - {type: lab_table, pose: [7.1, 2.8, -90], params: {size: [2.2, 0.8, 0.9], equipment: 3}}
  - {type: lab_table, pose: [3.0, 0.45, 180], params: {size: [2.0, 0.8, 0.9], equipment: 2}}
  - {type: shelf, pose: [5.0, 0.22, 180], params: {size: [1.2, 0.4, 2.0]}}
  - {type: cabinet, pose: [0.8, 0.24, 180], params: {size: [0.9, 0.45, 1.9], material: metal, door_material: metal, shelves: 3}}
  - {type: rack, pose: [7.15, 5.0, -90]}
  - {type: whiteboard, pose: [0.02, 5.0, 90], params: {size: [1.6, 1.1]}}
  - {type: stool, pose: [6.3, 2.4, 0]}
  - {type: plant, pose: [7.1, 5.7, 0], params: {height: 1.1}}
clutter: {count: 2, extra: 3, seed: 29, types: [box, bin, crate]}
variants:
  - {name: day, ceiling: none, daylight: cloudy, description: "LabD: early afternoon, windows the only light (no direct sun)"}
  - {name: night, ceiling: all, daylight: none, description: "LabN: after sunset, two rows of overhead fluorescent lights"}
  - lights-near
  - rainy
  - {name: dim-night, base: night, ceiling: none, night: true, description: "only one dim source"}
  - chairs-moved
  - cabinets-open
  - clutter-added
  - threshold
  - bump
