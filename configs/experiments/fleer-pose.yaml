# Relative pose, paper 001 protocol (Fleer & Moeller): random image pairs within each database
# (setting x variant) and across day/night; Tables 1/13, Figures 8/20/27, Table 9. The feature
# method needs the dataset's fisheye images (skipped with a warning without them); the full
# feature comparison is the pose-features experiment.
# Sample sizes are reduced from the paper's 10000 so that fleer-small runs in a few minutes on 2
# cores; raise same_pairs / cross_pairs for the full protocol.
name: fleer-pose
protocol: pose
description: "Relative-pose errors of MinWarping and the Visual Compass (paper 001 protocol)"
seed: 0
format: auto               # the dataset's first panorama format: pano288 for the fleer presets, an
                           # imported database's own geometry otherwise
methods:
  - name: minwarping
    method: minwarping
    description: "MinWarping: NSAD on edge-filtered images saturated as Table B.19's integer pixel scale does (127 / 2310.72), full 96x96 search"
    params: {edge_clip: 0.0549612}  # vpr.holistic.preprocessing.FLEER_EDGE_CLIP
  - name: minwarping-compass
    method: minwarping
    description: "MinWarping as published in paper 001 (the `fleer` preset: also compass acceleration 0.3)"
    params: {preset: fleer}
  - name: minwarping-default
    method: minwarping
    description: "MinWarping, library defaults (NSAD on edge-filtered images, no equalisation or edge saturation)"
    params: {}
  - name: compass
    method: compass
    description: "Visual Compass, 7 scale planes, edge filter (orientation only)"
    params: {}
  - name: orb500-2pt
    method: orb500-2pt
    description: "ORB-500 on the raw fisheye image, brute force + mutual check, two-point RANSAC (paper 001)"
    params: {}
pose:
  same_pairs: 1500          # per database (paper: 10000)
  cross_pairs: 1500         # per day/night database pair (paper: 10000)
  day: day
  night: night
  bin_width: 0.1
  min_bin_count: 50         # paper: 100 (with 10000 pairs per database)
  min_bearing_distance: 0.05
  runtime_pairs: 200
