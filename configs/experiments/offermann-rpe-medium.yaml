# Paper 000's relative-pose comparison at medium scale (issue 18): the hybrid MinWarping trained for
# relative pose estimation (`hybrid-mw-rpe-medium`, three training seeds, one `group`) against
# MinWarping with the edge filter on the same image pairs of offermann-medium's test split (Gantry
# Lab, Computer Lab II: 315 nodes on a 5 cm grid), within Lights and within No Lights and across the
# two; the place-recognition hybrid (`hybrid-mw-medium`) alongside, since paper 000 finds that the
# two trainings ask for different preprocessing. Every method runs the same coarse search (96 x 96,
# 9 planes, no compass acceleration, no fine search), so the preprocessing is the only difference.
# The report gives each group's mean over its seeds with bootstrap intervals over pairs, and the
# paired differences against minwarping-ef (pose.baseline). Train first (README "Medium presets"):
#   panonav train hybrid hybrid-mw-rpe-medium --dataset DATA --out runs/hybrid-mw-rpe-medium-s0 --seed 0
#   (and --seed 1, --seed 2 into -s1, -s2; the same for hybrid-mw-medium)
# Run paths are relative to the working directory.
name: offermann-rpe-medium
protocol: pose
description: "hybrid MW trained for RPE (3 seeds) vs MinWarping with edge filter: relative-pose errors on the same pairs"
seed: 0
format: auto
methods:
  - {name: minwarping-ef, method: minwarping, description: "MinWarping, edge filter, full 96 x 96 search",
     params: {edge_filter: true}}
  - {name: hybrid-mw-rpe-s0, method: hybrid-mw-rpe, group: hybrid-mw-rpe, params: {run: runs/hybrid-mw-rpe-medium-s0}}
  - {name: hybrid-mw-rpe-s1, method: hybrid-mw-rpe, group: hybrid-mw-rpe, params: {run: runs/hybrid-mw-rpe-medium-s1}}
  - {name: hybrid-mw-rpe-s2, method: hybrid-mw-rpe, group: hybrid-mw-rpe, params: {run: runs/hybrid-mw-rpe-medium-s2}}
  - {name: hybrid-mw-s0, method: hybrid-mw, group: hybrid-mw, params: {run: runs/hybrid-mw-medium-s0}}
  - {name: hybrid-mw-s1, method: hybrid-mw, group: hybrid-mw, params: {run: runs/hybrid-mw-medium-s1}}
  - {name: hybrid-mw-s2, method: hybrid-mw, group: hybrid-mw, params: {run: runs/hybrid-mw-medium-s2}}
pose:
  split: test
  variants: [lights, no-lights]
  day: lights
  night: no-lights
  same_pairs: 300           # per database (2 settings x 2 variants)
  cross_pairs: 600          # per Lights / No Lights pair of a setting, both directions
  bin_width: 0.1
  min_bin_count: 30
  min_bearing_distance: 0.05
  runtime_pairs: 20
  vector_field_setting: gantry-lab
  bootstrap: 1000
  confidence: 0.95
  baseline: minwarping-ef
