# Offermann et al. (paper 000): grid datasets for VPR with panoramic images, split as in Table 1.
#   training   : 9 settings on 20 cm square grids, illumination variants only
#   validation : Robotics Lab (20 cm, illumination) + Robotics Lab II (5 cm triangle grid)
#   test       : Gantry Lab + Computer Lab II (5 cm triangle grid)
# The 5 cm settings: equilateral triangle grid, 62 rows of 35 nodes (1.75 m x 2.7 m, every second
# row shifted by 2.5 cm); upright illumination variants, the "Lights"/"No Lights" variants tilted
# about x and y by +-5 and +-10 deg (8 tilted images per node and illumination), and rearranged
# objects (Table 2). Images: 384x64 colour (the bottom 64 rows of 384x99), HDR (10 exposures,
# Robertson, log tone mapping over the bracket's range; 16-bit PNG), random forward-direction shift
# per image, through the gantry camera model (configs/photometric/offermann.yaml).
# Where a scene offers no variant matching the paper's description the closest scene variant is
# used under its own name (e.g. Gantry Lab's "Sunny Morning Lights" -> lights-near).
name: offermann
description: "Paper 000 grid datasets (Table 1 split): 20 cm training grids, 5 cm triangle grids with tilt and rearranged objects"
seed: 2024
formats: [pano384]
hdr: true
hdr_exposures: 10          # paper 000: 5 double exposures, halving from 51.2 ms to 0.1 ms (512x)
photometric: offermann     # its gantry camera: fixed gain, one exposure per setting
random_shift: true
headings_deg: [0]
clearance: 0.02
grids:
  triangle5: {layout: triangle, spacing: 0.05, nx: 35, ny: 62, origin: center}
settings:
  # ---------------------------------------------------------------- training (20 cm grids)
  - name: computer-lab
    split: training
    grid: {layout: square, spacing: 0.2, nx: 19, ny: 11}
    variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, morning, shutters, curtains, projector, night]
  - name: uni-office
    split: training
    grid: {layout: square, spacing: 0.2, nx: 10, ny: 7}
    variants: [lights-on, lights-off, lights-near, sunny, cloudy, rainy, morning, shutters, curtains, point-lights, night]
  - name: blank-living-room
    split: training
    grid: {layout: square, spacing: 0.2, nx: 12, ny: 9}
    variants: [lights-on, lights-off, sunny, cloudy, rainy, morning, shutters, curtains, night]
  - name: blank-storage-room
    split: training
    grid: {layout: square, spacing: 0.2, nx: 10, ny: 7}
    variants: [lights-on, lights-off, lights-near, lights-far, cloudy, rainy, point-lights, night]
  - name: home-office
    split: training
    grid: {layout: square, spacing: 0.2, nx: 9, ny: 7}
    variants: [lights-on, lights-off, sunny, cloudy, rainy, morning, curtains, shutters, point-lights, night]
  - name: large-living-room   # the sofa stands in the scene's capture area: use the free part
    split: training
    grid: {layout: square, spacing: 0.2, nx: 8, ny: 12, origin: [3.95, 1.7]}
    variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, morning, shutters, curtains, point-lights, night]
  - name: long-hallway
    split: training
    grid: {layout: square, spacing: 0.2, nx: 20, ny: 5}
    variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, morning, shutters, night]
  - name: small-living-room   # the coffee table stands in the capture area: use the free part
    split: training
    grid: {layout: square, spacing: 0.2, nx: 9, ny: 4, origin: [1.45, 1.35]}
    variants: [lights-on, lights-off, sunny, cloudy, rainy, morning, curtains, shutters, point-lights, night]
  - name: short-hallway
    split: training
    grid: {layout: square, spacing: 0.2, nx: 10, ny: 4}
    variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, shutters, night]
  # ---------------------------------------------------------------- validation
  - name: robotics-lab
    split: validation
    grid: {layout: square, spacing: 0.2, nx: 16, ny: 11}
    variants: [lights-on, lights-off, lights-near, lights-far, sunny, cloudy, rainy, morning, shutters, curtains, point-lights, night]
  - name: robotics-lab-ii     # a stool intrudes the capture area's south edge: grid moved north
    split: validation
    grid: {layout: triangle, spacing: 0.05, nx: 35, ny: 62, origin: [1.3, 1.675]}
    variants:
      - {name: lights, scene_variant: lights-on}
      - {name: no-lights, scene_variant: lights-off}
      - {name: moody, scene_variant: point-lights, description: "shutters and point lights"}
      - {name: beamer, scene_variant: shutters, description: "substitute: no projector in this scene"}
      - {name: winlit, scene_variant: lights-near, description: "window-side ceiling lights"}
      - {name: doorlit, scene_variant: lights-far, description: "door-side ceiling lights"}
      - {name: curtains, scene_variant: sunny, description: "substitute: no curtains in this scene"}
      - rainy
      - cloudy
      - {name: chairs, scene_variant: chairs-moved, illumination: lights-on, arrangement: chairs-moved}
    tilt: {of: [lights, no-lights], axes: [x, y], angles_deg: [-10, -5, 5, 10]}
  # ---------------------------------------------------------------- test
  - name: gantry-lab
    split: test
    grid: triangle5
    variants:
      - {name: lights, scene_variant: lights-on}
      - {name: no-lights, scene_variant: lights-off}
      - cloudy
      - lights-near
      - sunny
      - lights-far
      - {name: open-cabinets, scene_variant: cabinets-open, illumination: lights-on, arrangement: cabinets-open}
      - {name: clutter, scene_variant: clutter-added, illumination: lights-on, arrangement: clutter-added}
    tilt: {of: [lights, no-lights], axes: [x, y], angles_deg: [-10, -5, 5, 10]}
  - name: computer-lab-ii
    split: test
    grid: triangle5
    variants:
      - {name: lights, scene_variant: lights-on}
      - {name: no-lights, scene_variant: lights-off}
      - {name: lights-close, scene_variant: lights-near}
      - lights-far
      - rainy
      - {name: sunny-morning, scene_variant: morning}
      - {name: no-shutters-cloudy, scene_variant: cloudy}
    tilt: {of: [lights, no-lights], axes: [x, y], angles_deg: [-10, -5, 5, 10]}
