# Blank Living Room (paper 000, training): an unfurnished living room: bare walls, a radiator
# under each window, curtains, a ceiling lamp, a few moving boxes and a plant left behind.
name: blank-living-room
title: Blank Living Room
description: Empty living room with windows, curtains, radiators, a few boxes.
seed: 31
room:
  size: [5.6, 4.6]
  height: 2.6
  wall: {color: [0.93, 0.9, 0.84]}
  floor: {color: [0.7, 0.55, 0.38], texture: gradient, color2: [0.6, 0.46, 0.3], repeat: [3.0, 1.0]}
  ceiling: {color: [0.97, 0.97, 0.96]}
capture_area: [1.6, 4.0, 1.4, 3.2]
doors: [{wall: east, offset: 0.8, color: [0.92, 0.92, 0.9]}, {wall: south, offset: 4.8, color: [0.92, 0.92, 0.9]}]
windows:
  - {wall: north, offset: 1.6, width: 1.5, height: 1.5, sill: 0.7}
  - {wall: north, offset: 4.0, width: 1.5, height: 1.5, sill: 0.7}
  - {wall: west, offset: 2.3, width: 1.2, height: 1.4, sill: 0.8}
lights:
  ceiling: [[2.8, 2.3]]
  panel: [0.4, 0.4]
  intensity: 0.7
furniture:
  - {type: radiator, pose: [1.6, 4.53, 0], params: {size: [1.2, 0.5]}}
  - {type: radiator, pose: [4.0, 4.53, 0], params: {size: [1.2, 0.5]}}
  - {type: crates, pose: [4.9, 0.45, 15], params: {count: 3}}
  - {type: crates, pose: [0.5, 0.5, -10], params: {count: 2, size: [0.5, 0.4]}}
  - {type: plant, pose: [0.4, 4.2, 0], params: {height: 1.3}}
clutter: {count: 2, extra: 4, seed: 7, types: [box, bag]}
variants: [lights-on, lights-off, sunny, cloudy, rainy, morning, shutters, curtains, night,
           clutter-added, carpet, threshold]
