# offermann, reduced so it generates in a few minutes on 2 cores (about 1000 HDR images): the same
# split (Table 1) and the same kinds of variants on smaller grids. Training and Robotics Lab: 3 x 3
# nodes of the 20 cm grid with 3 illuminations. The 5 cm settings: a 7 x 5 triangle grid (5 cm
# edges, odd rows shifted by 2.5 cm; enough for 2x and 4x subsampling) with Lights and No Lights
# upright and tilted about x by 5 and 10 deg, and one rearranged variant where the paper has
# them -- every appearance subset of paper 000 is present. HDR and the random shift as in the full
# preset.
name: offermann-small
description: "offermann reduced: 3x3 20 cm grids, 7x5 5 cm triangle grids, fewer variants"
seed: 2024
formats: [pano384]
hdr: true
hdr_exposures: 10          # paper 000: 5 double exposures, halving from 51.2 ms to 0.1 ms (512x)
photometric: offermann     # its gantry camera: fixed gain, one exposure per setting
random_shift: true
headings_deg: [0]
clearance: 0.02
grids:
  square20: {layout: square, spacing: 0.2, nx: 3, ny: 3, origin: center}
  triangle5: {layout: triangle, spacing: 0.05, nx: 7, ny: 5, origin: center}
settings:
  - {name: computer-lab, split: training, grid: square20, variants: [lights-on, lights-off, rainy]}
  - {name: uni-office, split: training, grid: square20, variants: [lights-on, lights-off, rainy]}
  - {name: blank-living-room, split: training, grid: square20, variants: [lights-on, lights-off, rainy]}
  - {name: blank-storage-room, split: training, grid: square20, variants: [lights-on, lights-off, rainy]}
  - {name: home-office, split: training, grid: square20, variants: [lights-on, lights-off, rainy]}
  - {name: large-living-room, split: training, grid: {layout: square, spacing: 0.2, nx: 3, ny: 3, origin: [4.2, 2.2]},
     variants: [lights-on, lights-off, rainy]}
  - {name: long-hallway, split: training, grid: square20, variants: [lights-on, lights-off, rainy]}
  - {name: small-living-room, split: training, grid: {layout: square, spacing: 0.2, nx: 3, ny: 3, origin: [1.9, 1.35]},
     variants: [lights-on, lights-off, rainy]}
  - {name: short-hallway, split: training, grid: square20, variants: [lights-on, lights-off, rainy]}
  - {name: robotics-lab, split: validation, grid: square20, variants: [lights-on, lights-off, rainy]}
  - name: robotics-lab-ii
    split: validation
    grid: triangle5
    variants:
      - {name: lights, scene_variant: lights-on}
      - {name: no-lights, scene_variant: lights-off}
      - {name: chairs, scene_variant: chairs-moved, illumination: lights-on, arrangement: chairs-moved}
    tilt: {of: [lights, no-lights], axes: [x], angles_deg: [5, 10]}
  - name: gantry-lab
    split: test
    grid: triangle5
    variants:
      - {name: lights, scene_variant: lights-on}
      - {name: no-lights, scene_variant: lights-off}
      - {name: open-cabinets, scene_variant: cabinets-open, illumination: lights-on, arrangement: cabinets-open}
    tilt: {of: [lights, no-lights], axes: [x], angles_deg: [5, 10]}
  - name: computer-lab-ii
    split: test
    grid: triangle5
    variants:
      - {name: lights, scene_variant: lights-on}
      - {name: no-lights, scene_variant: lights-off}
    tilt: {of: [lights, no-lights], axes: [x], angles_deg: [5, 10]}
