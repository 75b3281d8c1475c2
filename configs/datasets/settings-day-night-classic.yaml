# settings-day-night with lighting: classic (MuJoCo's lights), for side-by-side comparisons.
name: settings-day-night-classic
description: "settings-day-night with the classic MuJoCo lighting"
seed: 2026
formats: [pano288]
hdr: false
prefilter: true     # paper 001 Table B.19: 7x7 rectangular averaging while unfolding
random_shift: false
random_yaw: true    # continuous random yaw per image: orientation errors not quantised to 90 deg
lighting: classic   # MuJoCo's classic lights, no camera model (compare with settings-day-night)
headings_deg: [0, 90, 180, 270]
clearance: 0.05
grids:
  small: {layout: square, spacing: 0.2, nx: 6, ny: 4, origin: center}
settings:
  - {name: blank-living-room, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: blank-storage-room, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: lights-on, illumination: lights}]}
  - {name: computer-lab, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: computer-lab-ii, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: gantry-lab, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: home-office, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: lab, split: test, grid: small, variants: [day, night, {name: lights, scene_variant: night, illumination: lights}]}
  - {name: large-living-room, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: long-hallway, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: office, split: test, grid: small, variants: [day, night, {name: lights, scene_variant: night, illumination: lights}]}
  - {name: robotics-lab, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: robotics-lab-ii, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: short-hallway, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: small-living-room, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
  - {name: uni-office, split: test, grid: small, variants: [{name: day, scene_variant: lights-off, illumination: day}, night, {name: lights, scene_variant: shutters, illumination: lights}]}
