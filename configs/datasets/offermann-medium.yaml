# offermann between offermann-small and the paper's full grids (issue 18): discriminative validation
# and test maps, and a training split that covers paper 000's appearance subsets.
#   training   : the 9 settings of Table 1 on 5 x 5 nodes of the 20 cm grid (5 x 4 where the free
#                area is narrow) under 4 illuminations (lights on / off, sunny (cloudy in the storage room, which has no sun), night) and the
#                lights-on variant tilted about x by 5 and 10 deg.
#   validation : Robotics Lab, 8 x 6 nodes of the 20 cm grid, 4 illuminations (the retrieval
#                validation map: 48 nodes, so recall@10 is not 1 by construction); Robotics Lab II,
#                a 15 x 21 triangle grid (5 cm edges, 0.7 m x 0.87 m, 315 nodes) with Lights, No
#                Lights, Sunny, moved chairs and Lights / No Lights tilted about x by 5 and 10 deg.
#   test       : Gantry Lab and Computer Lab II on the same 15 x 21 triangle grid (open cabinets in
#                Gantry Lab). At 10 / 20 / 40 cm spacing a map holds 77 / 24 / 6 nodes.
# HDR, camera model and random shift as in the full preset.
name: offermann-medium
description: "offermann between small and full: 5x5 20 cm training grids with tilt, 15x21 5 cm triangle grids"
seed: 2024
formats: [pano384]
hdr: true
hdr_exposures: 10          # paper 000: 5 double exposures, halving from 51.2 ms to 0.1 ms (512x)
photometric: offermann     # its gantry camera: fixed gain, one exposure per setting
random_shift: true
headings_deg: [0]
clearance: 0.02
grids:
  square20: {layout: square, spacing: 0.2, nx: 5, ny: 5, origin: center}
  triangle5: {layout: triangle, spacing: 0.05, nx: 15, ny: 21, origin: center}
settings:
  - {name: computer-lab, split: training, grid: square20, variants: [lights-on, lights-off, sunny, night],
     tilt: {of: [lights-on], axes: [x], angles_deg: [5, 10]}}
  - {name: uni-office, split: training, grid: square20, variants: [lights-on, lights-off, sunny, night],
     tilt: {of: [lights-on], axes: [x], angles_deg: [5, 10]}}
  - {name: blank-living-room, split: training, grid: square20, variants: [lights-on, lights-off, sunny, night],
     tilt: {of: [lights-on], axes: [x], angles_deg: [5, 10]}}
  - {name: blank-storage-room, split: training, grid: square20, variants: [lights-on, lights-off, cloudy, night],
     tilt: {of: [lights-on], axes: [x], angles_deg: [5, 10]}}
  - {name: home-office, split: training, grid: square20, variants: [lights-on, lights-off, sunny, night],
     tilt: {of: [lights-on], axes: [x], angles_deg: [5, 10]}}
  - {name: large-living-room, split: training, grid: {layout: square, spacing: 0.2, nx: 5, ny: 5, origin: [3.95, 1.7]},
     variants: [lights-on, lights-off, sunny, night], tilt: {of: [lights-on], axes: [x], angles_deg: [5, 10]}}
  - {name: long-hallway, split: training, grid: square20, variants: [lights-on, lights-off, sunny, night],
     tilt: {of: [lights-on], axes: [x], angles_deg: [5, 10]}}
  - {name: small-living-room, split: training, grid: {layout: square, spacing: 0.2, nx: 5, ny: 4, origin: [1.45, 1.35]},
     variants: [lights-on, lights-off, sunny, night], tilt: {of: [lights-on], axes: [x], angles_deg: [5, 10]}}
  - {name: short-hallway, split: training, grid: {layout: square, spacing: 0.2, nx: 5, ny: 4, origin: center},
     variants: [lights-on, lights-off, sunny, night], tilt: {of: [lights-on], axes: [x], angles_deg: [5, 10]}}
  - {name: robotics-lab, split: validation, grid: {layout: square, spacing: 0.2, nx: 8, ny: 6, origin: center},
     variants: [lights-on, lights-off, sunny, night]}
  - name: robotics-lab-ii
    split: validation
    grid: triangle5
    variants:
      - {name: lights, scene_variant: lights-on}
      - {name: no-lights, scene_variant: lights-off}
      - sunny
      - {name: chairs, scene_variant: chairs-moved, illumination: lights-on, arrangement: chairs-moved}
    tilt: {of: [lights, no-lights], axes: [x], angles_deg: [5, 10]}
  - name: gantry-lab
    split: test
    grid: triangle5
    variants:
      - {name: lights, scene_variant: lights-on}
      - {name: no-lights, scene_variant: lights-off}
      - sunny
      - {name: open-cabinets, scene_variant: cabinets-open, illumination: lights-on, arrangement: cabinets-open}
    tilt: {of: [lights, no-lights], axes: [x], angles_deg: [5, 10]}
  - name: computer-lab-ii
    split: test
    grid: triangle5
    variants:
      - {name: lights, scene_variant: lights-on}
      - {name: no-lights, scene_variant: lights-off}
      - sunny
    tilt: {of: [lights, no-lights], axes: [x], angles_deg: [5, 10]}
