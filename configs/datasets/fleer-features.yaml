# paper 001's feature-vs-holistic comparison on rendered data: the fleer-small grid plus the raw
# fisheye image (480 x 480 equidistant, the feature methods' input) and a rough-ground copy of the
# day database in which every image has its own random tilt of at most 3 deg in a random direction
# (paper 001 Section 2.4.3 tilts up to 3 deg; two views tilted differently break planar motion).
# A 6 x 4 grid at 15 cm, 4 headings, 2 settings: 576 views, each as pano288 and fisheye.
# fleer-features-hires is the same at the paper camera resolution.
name: fleer-features
description: "fleer 6x4 at 15 cm, 4 headings, day / night / day with a random tilt <= 3 deg per image, pano288 + fisheye"
seed: 2017
formats: [pano288, fisheye]
hdr: false
prefilter: true     # paper 001 Table B.19 (pano288 only; the fisheye image is not filtered)
random_shift: false
random_yaw: true    # continuous random yaw per image: orientation errors not quantised to 90 deg
headings_deg: [0, 90, 180, 270]
clearance: 0.05
grids:
  fleer: {layout: square, spacing: 0.15, nx: 6, ny: 4, origin: center}
settings:
  - name: lab
    split: test
    grid: fleer
    variants: [day, night, {name: day-tilt-random3, scene_variant: day, illumination: day, random_tilt_deg: 3}]
  - name: office
    split: test
    grid: fleer
    variants: [day, night, {name: day-tilt-random3, scene_variant: day, illumination: day, random_tilt_deg: 3}]
