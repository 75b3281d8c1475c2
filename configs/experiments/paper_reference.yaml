# Numbers and findings of the two papers, quoted next to our figures in the evaluation reports.
# Every entry names its source (table / figure / section). Angles in degrees, times in milliseconds.
# This file is not an experiment (panonav evaluate ignores it as an experiment name).

fleer-pose:
  paper: "001 (Fleer & Moeller, holistic vs feature-based relative pose on a cleaning robot)"
  databases: "Lab/Office, 16x12 grid of ~15 cm, 4 headings, day (D) and night (N); 768 images each"
  samples: "10000 random pairs per database (same) and per day/night database pair (cross)"
  errors:
    # Table 1 (same database, full resolution; Min-Warping row identical to Table 2)
    same:
      source: "paper 001 Table 1, Min-Warping row"
      minwarping: {orientation: {mean: 1.89, median: 0.54, p95: 3.52},
                   bearing: {mean: 3.02, median: 1.73, p95: 8.20}}
      compass: {orientation: {mean: 12.37, median: 8.18, p95: 33.12}}
      compass_source: "paper 001 Table A.16, visual compass (unfiltered) row"
    # Table 13 (day/night across databases; Min-Warping row identical to Table 14)
    cross:
      source: "paper 001 Table 13, Min-Warping row"
      minwarping: {orientation: {mean: 10.52, median: 1.23, p95: 86.91},
                   bearing: {mean: 13.02, median: 4.02, p95: 64.85}}
      compass: {orientation: {mean: 20.45, median: 12.03, p95: 82.41}}
      compass_source: "paper 001 Table A.17, visual compass (unfiltered) row"
  targets:
    # Issue 11 "Must show" for the default lighting (checked per dataset by the comparison report).
    source: "issue 11 targets from paper 001 Tables 1 and 13"
    method: minwarping
    checks:
      - {figure: cross_bearing_median_deg, op: "<=", bound: 6.0, paper: 4.02}
      - {figure: cross_bearing_mean_deg, op: ">=", bound: 2.0, relative: cross_bearing_median_deg, paper: 3.24}
      - {figure: cross_orientation_median_deg, op: "<=", bound: 2.0, paper: 1.23}
      - {figure: same_bearing_median_deg, op: "<=", bound: 2.5, paper: 1.73}
      - {figure: same_bearing_p95_deg, op: "<=", bound: 15.0, paper: 8.20}
  runtime:
    source: "paper 001 Table 9 (Min-Warping, single core; desktop = Core i7-4790K, embedded = Atom N2600)"
    desktop: {preprocessing: {median: 1.1, p95: 1.2}, column distances: {median: 3.5, p95: 3.5},
              search: {median: 3.1, p95: 3.3}}
    embedded: {preprocessing: {median: 11.9, p95: 12.0}, column distances: {median: 57.6, p95: 58.0},
               search: {median: 95.5, p95: 99.1}}
    homing_desktop: {median: 7.8, p95: 7.9}
    homing_source: "paper 001 Table 10, Min-Warping row (preprocessing of one image + pose)"
  figures:
    fig8: "paper 001 Figure 8: Min-Warping errors over capture distance, same database; median solid, 95th percentile dashed, 10 cm bins, y axis to 30 deg"
    fig20: "paper 001 Figure 20: Min-Warping errors over capture distance, day/night; y axis to 180 deg"
    fig27: "paper 001 Figure 27a: Min-Warping bearing vector field, OfficeD database (half resolution)"
  findings:
    - id: median_below_5deg
      text: "Median errors below 5 deg across most capture distances under constant illumination"
      source: "paper 001 Section 4.1"
    - id: tails_grow_at_range
      text: "Min-Warping's 95th percentile rises sharply at short or long capture distances"
      source: "paper 001 Section 4.1 (Figure 8)"
    - id: errors_grow_with_distance
      text: "Min-Warping errors grow with capture distance (long-range bins have larger medians)"
      source: "paper 001 Figures 8 and 20; Section 4.3 'except at long distances'"
    - id: daynight_mean_far_above_median
      text: "Day/night pairs raise the mean bearing error far above the median (13.02 vs 4.02 deg)"
      source: "paper 001 Table 13, Section 4.3"
    - id: daynight_worse_than_same
      text: "Day/night pairs have larger Min-Warping errors than same-database pairs"
      source: "paper 001 Tables 1 and 13"
    - id: daynight_failures
      text: "Day/night pairs show failures with bearing errors above 90 deg"
      source: "paper 001 Section 4.3"
    - id: minwarping_beats_compass_orientation
      text: "Full Min-Warping gives lower orientation errors than the visual compass"
      source: "paper 001 Appendix A, Tables A.16/A.17"

offermann-vpr:
  paper: "000 (Offermann, hybrid neural network models for VPR with panoramic images)"
  test_partition: "Gantry Lab + Computer Lab II, 5 cm triangle grids, subsampled to 10/20/40 cm"
  pr_auc:
    source: "paper 000 Fig. 17"
    note: >-
      The PR AUC values of Fig. 17 are printed only inside the figure (a heat map), which is not
      part of the paper's text available here; no numbers are quoted, only the findings below.
  figures:
    fig17: "paper 000 Fig. 17: PR AUC on the test partition, methods x appearance subsets x spacing"
    fig19: "paper 000 Fig. 19: similarity over capture distance, 5 cm bins, mean and standard deviation"
    fig20: "paper 000 Fig. 20: similarity over capture distance for sparse features (inliers vs alignment)"
  findings:
    - id: illumination_harder_than_rearranged
      text: "Illumination changes are more challenging than rearranged objects"
      source: "paper 000 Section 'VPR quality with hybrid models and sparse local features'"
    - id: finer_grid_harder
      text: "Finer grid spacings are more challenging than coarser ones"
      source: "paper 000 Section 'VPR quality with hybrid models and sparse local features'"
    - id: tilt_is_hard
      text: "VPR quality under camera tilt is low for most methods"
      source: "paper 000 Fig. 17 discussion"
    - id: compass_tilt_tolerance
      text: "Visual Compass offers better tilt tolerance than MinWarping (similar upright quality)"
      source: "paper 000 Fig. 17 discussion"
    - id: edge_filter_helps_illumination
      text: "Edge filtering helps under illumination change (EF baselines vs raw images)"
      source: "issue 2 (expected finding); paper 000 uses EF as its baseline preprocessing but reports no raw-image numbers"
    - id: similarity_falls_with_distance
      text: "Visual Compass similarity decreases with capture distance"
      source: "paper 000 Fig. 19"
    - id: minwarping_neighbour_similarity
      text: "For MinWarping with EF, neighbouring nodes (0.4 m) are on average more similar than the same position"
      source: "paper 000 Fig. 19 discussion (hybrid MinWarping; 'also observed for MinWarping with EF')"
