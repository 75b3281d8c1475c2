# offermann-small with lighting: classic (MuJoCo's lights), for side-by-side comparisons with the
# default lighting of offermann-small (same settings, grids, variants, HDR and random shift).
name: offermann-small-classic
description: "offermann-small with the classic MuJoCo lighting (for side-by-side comparisons)"
seed: 2024
formats: [pano384]
hdr: true
hdr_exposures: 10
random_shift: true
lighting: classic   # MuJoCo classic lights, no camera model (compare with offermann-small)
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
