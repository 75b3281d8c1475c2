# Paper 001's main comparison: MinWarping against sparse features (ORB-500 / ORB-1500 / SIFT with
# two-point and five-point RANSAC, BRISK and AKAZE with two-point RANSAC, on the raw fisheye image)
# and the learned ALIKED + LightGlue stand-in; Tables 1, 3, 10, 13 and the tilt comparison. Run it
# on a dataset with the fisheye format (e.g. the fleer-features preset, whose rough-ground day copy
# has a random tilt of at most 3 deg per image; fleer-features-hires at the paper's resolution).
# Sample sizes are reduced: without ALIKED it took about 17 minutes on fleer-features here (2 shared
# cores under load); ALIKED adds about 2-3 s per image on one core.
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
  - {name: brisk-2pt, method: brisk-2pt, description: "BRISK, brute force Hamming + mutual check, two-point RANSAC"}
  - {name: akaze-2pt, method: akaze-2pt, description: "AKAZE, brute force Hamming + mutual check, two-point RANSAC"}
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
