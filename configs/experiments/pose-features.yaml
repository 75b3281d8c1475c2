# Paper 001's main comparison: MinWarping against sparse features (ORB-500 / ORB-1500 / SIFT with
# two-point and five-point RANSAC on the raw fisheye image) and the learned ALIKED + LightGlue
# stand-in; Tables 1, 3, 10, 13 and the tilt comparison. Run it on a dataset with the fisheye
# format (e.g. the fleer-features preset, which also has a 3 deg tilted variant). Sample sizes are
# reduced so that it finishes in about 10 minutes on 2 cores.
name: pose-features
protocol: pose
description: "Relative pose: MinWarping vs sparse-feature baselines (paper 001 Tables 1, 3, 10, 13)"
seed: 0
format: pano288
methods:
  - name: minwarping-compass
    method: minwarping
    description: "MinWarping with compass acceleration 0.3 (paper 001 Table B.19): the in-run reference"
    params: {preset: fleer}
  - {name: orb500-2pt, method: orb500-2pt, description: "ORB-500, brute force + mutual check, two-point RANSAC"}
  - {name: orb1500-2pt, method: orb1500-2pt, description: "ORB-1500, two-point RANSAC"}
  - {name: orb1500-5pt, method: orb1500-5pt, description: "ORB-1500, five-point RANSAC"}
  - {name: sift-2pt, method: sift-2pt, description: "SIFT, brute force L2 + mutual check, two-point RANSAC"}
  - {name: sift-5pt, method: sift-5pt, description: "SIFT, five-point RANSAC"}
  - {name: aliked-lg-5pt, method: aliked-lg-5pt, description: "ALIKED + LightGlue, five-point RANSAC (SuperPoint + SphereGlue stand-in)"}
pose:
  same_pairs: 300
  cross_pairs: 300
  day: day
  night: night
  bin_width: 0.1
  min_bin_count: 30
  min_bearing_distance: 0.05
  runtime_pairs: 40
