# Fleer (paper 001): the robot databases Lab and Office, each a 16 x 12 grid of locations covering
# 225 cm x 165 cm (15 cm spacing), 4 headings per location (0, 90, 180, 270 deg, parallel to the
# grid axes), recorded by day (LabD / OfficeD) and night (LabN / OfficeN): 768 images per database.
# Images: 288x48 grey panoramas (elevation 0..75 deg), no HDR, no random shift, a continuous random yaw per image.
name: fleer
description: "Paper 001 databases Lab and Office: 16x12 grid, 15 cm, 4 headings, day and night"
seed: 2017
formats: [pano288]
hdr: false
prefilter: true     # paper 001 Table B.19: 7x7 rectangular averaging while unfolding
random_shift: false
random_yaw: true    # continuous random yaw per image: orientation errors not quantised to 90 deg
headings_deg: [0, 90, 180, 270]
clearance: 0.05
grids:
  fleer: {layout: square, spacing: 0.15, nx: 16, ny: 12, origin: center}
settings:
  - {name: lab, split: test, grid: fleer, variants: [day, night]}
  - {name: office, split: test, grid: fleer, variants: [day, night]}
