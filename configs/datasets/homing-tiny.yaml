# A tiny training set for the hybrid model of `make demo` (seconds to render): the homing
# environment's observation format (pano288, no prefilter, no HDR), office for training and lab
# for validation, day and night (the bakes fleer-small already made), a 5 x 4 grid at 20 cm, one
# heading with a continuous random yaw.
name: homing-tiny
description: "tiny hybrid training set in the homing env's format: office (training), lab (validation)"
seed: 14
formats: [pano288]
hdr: false
prefilter: false
random_shift: false
random_yaw: true
headings_deg: [0]
clearance: 0.05
grids:
  tiny: {layout: square, spacing: 0.2, nx: 5, ny: 4, origin: center}
settings:
  - {name: office, split: training, grid: tiny, variants: [day, night]}
  - {name: lab, split: validation, grid: tiny, variants: [day, night]}
