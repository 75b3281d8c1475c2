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
    description: "MinWarping, defaults (NSAD on edge-filtered images, full 96x96 search)"
    params: {}
  - name: minwarping-compass
    method: minwarping
    description: "MinWarping with compass acceleration 0.3 (paper 001 Table B.19)"
    params: {compass_fraction: 0.3}  # NSAD; the `fleer` preset (Table B.19 as published) also averages NSADA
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
