# fleer, reduced so it generates in about a minute on 2 cores: an 8 x 6 grid at 30 cm, twice the
# paper's 15 cm spacing, so that it covers the paper's capture area (2.1 x 1.5 m against 2.25 x
# 1.65 m, centred): the pooled error figures depend on the distribution of pair distances (bearing
# errors grow towards short baselines, paper 001 Fig. 8), and a quarter of the paper's grid at 15 cm
# would sample only pairs up to 1.25 m apart. 4 headings, day and night: 192 views per database,
# each as pano288 and as the raw 480 x 480 fisheye image (the sparse-feature baselines read it).
name: fleer-small
description: "fleer reduced: 8x6 grid at 30 cm over the paper's capture area, 4 headings, day and night"
seed: 2017
formats: [pano288, fisheye]   # fisheye: the raw image of the sparse-feature baselines
hdr: false
prefilter: true     # paper 001 Table B.19: 7x7 rectangular averaging while unfolding
random_shift: false
random_yaw: true    # continuous random yaw per image: orientation errors not quantised to 90 deg
# lighting: left to the scene (the default lighting); fleer-small-classic holds the classic one
headings_deg: [0, 90, 180, 270]
clearance: 0.05
grids:
  fleer: {layout: square, spacing: 0.3, nx: 8, ny: 6, origin: center}
settings:
  - {name: lab, split: test, grid: fleer, variants: [day, night]}
  - {name: office, split: test, grid: fleer, variants: [day, night]}
