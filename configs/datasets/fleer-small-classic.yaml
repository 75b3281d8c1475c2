# fleer-small with lighting: classic (MuJoCo's lights), for side-by-side comparisons with the default
# lighting of fleer-small: the same 8 x 6 grid at 30 cm, 4 headings, day and night, random yaw.
name: fleer-small-classic
description: "fleer-small with the classic MuJoCo lighting (for side-by-side comparisons)"
seed: 2017
formats: [pano288]
hdr: false
prefilter: true     # paper 001 Table B.19: 7x7 rectangular averaging while unfolding
random_shift: false
random_yaw: true    # continuous random yaw per image: orientation errors not quantised to 90 deg
lighting: classic   # MuJoCo's classic lights, no camera model (compare with fleer-small)
headings_deg: [0, 90, 180, 270]
clearance: 0.05
grids:
  fleer: {layout: square, spacing: 0.3, nx: 8, ny: 6, origin: center}
settings:
  - {name: lab, split: test, grid: fleer, variants: [day, night]}
  - {name: office, split: test, grid: fleer, variants: [day, night]}
