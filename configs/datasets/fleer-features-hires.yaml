# fleer-features at paper 001's camera resolution: the raw fisheye image has an 880-pixel image
# disc (camera equidistant185-880; the paper's Table 3 counts features on such a disc), rendered
# from 512 px cube faces, so SIFT finds more features (about 990 per image against 630 on the 480 px
# image from 128 px faces; paper 001 Table 3: 1579). Same grid and variants: day, night and a
# rough-ground copy of day with a random tilt of at most 3 deg per image. 576 views, each as
# pano288 and fisheye; about 4x the render time of fleer-features (460 s against 110 s, 1 worker).
name: fleer-features-hires
description: "880 px fisheye (paper 001 image disc), 512 px faces; fleer 6x4 at 15 cm, 4 headings, day / night / day with a random tilt <= 3 deg per image, pano288 + fisheye"
seed: 2017
camera: equidistant185-880
face_size: 512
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
