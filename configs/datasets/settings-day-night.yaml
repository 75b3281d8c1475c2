# Illumination pairs in every shipped setting, for paper 001's day/night protocol (`panonav evaluate
# settings-day-night` and `settings-day-lights`, whose reports give each database and each day/night
# pair separately): a 6 x 4 grid at 20 cm
# (centred in the capture area), 4 headings with a continuous random yaw, pano288 with the paper's
# prefilter. Three illuminations per setting:
# - day: daylight through the windows, ceiling lights off (lab, office: their paper 001 `day`;
#   the other settings: `lights-off`);
# - lights: the ceiling lights with no daylight, paper 001's night (lab, office: their `night`;
#   the other settings: `shutters`, the sun outside closed shutters; blank-storage-room, which has
#   no shutters for its one small window: `lights-on`);
# - night: each setting's own night (lab, office: the ceiling lights again; the other settings:
#   one dim night source, a harder change than the paper's).
# The experiment settings-day-night pairs day with night; settings-day-lights pairs it with lights.
# 96 views per variant, 4320 in all.
name: settings-day-night
description: "every setting: day (daylight, lights off), lights (ceiling lights, no daylight) and night, 6x4 grid at 20 cm"
seed: 2026
formats: [pano288]
hdr: false
prefilter: true     # paper 001 Table B.19: 7x7 rectangular averaging while unfolding
random_shift: false
random_yaw: true    # continuous random yaw per image: orientation errors not quantised to 90 deg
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
