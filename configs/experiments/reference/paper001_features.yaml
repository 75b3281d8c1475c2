# Paper 001 (Fleer & Moeller) numbers of the sparse-feature baselines, full-resolution images,
# for the feature sections of the fleer-pose report (vpr.features.report). Keys are panonav's
# method preset names; errors in degrees, runtimes in ms (desktop = Core i7-4790K, one core).
errors:
  same:
    source: "paper 001 Table 1 (same database, RANSAC limited to 1000 iterations)"
    orb500-2pt:  {orientation: [1.22, 0.46, 2.53],  bearing: [2.21, 0.97, 7.00]}
    orb500-5pt:  {orientation: [8.85, 1.51, 43.42], bearing: [21.01, 5.67, 112.87]}
    orb1500-2pt: {orientation: [0.47, 0.33, 1.18],  bearing: [1.08, 0.66, 3.40]}
    orb1500-5pt: {orientation: [3.40, 0.66, 16.10], bearing: [8.58, 2.52, 39.76]}
    sift-2pt:    {orientation: [0.32, 0.25, 0.80],  bearing: [0.99, 0.64, 3.07]}
    sift-5pt:    {orientation: [1.99, 0.40, 9.67],  bearing: [4.24, 1.21, 19.13]}
    surf-2pt:    {orientation: [0.33, 0.26, 0.85],  bearing: [0.88, 0.60, 2.60]}
    surf-5pt:    {orientation: [2.83, 0.63, 12.53], bearing: [6.84, 2.41, 28.30]}
    brisk-2pt:   {orientation: [0.51, 0.28, 0.94],  bearing: [0.97, 0.62, 2.68]}
    brisk-5pt:   {orientation: [5.84, 1.08, 25.74], bearing: [13.39, 4.49, 57.48]}
    minwarping:  {orientation: [1.89, 0.54, 3.52],  bearing: [3.02, 1.73, 8.20]}
  cross:
    source: "paper 001 Table 13 (day/night across databases)"
    orb500-2pt:  {orientation: [52.68, 24.14, 158.35], bearing: [50.62, 30.02, 159.56]}
    orb500-5pt:  {orientation: [68.68, 61.83, 161.70], bearing: [82.55, 78.81, 169.35]}
    orb1500-2pt: {orientation: [27.15, 2.09, 135.94],  bearing: [24.38, 3.38, 126.34]}
    orb1500-5pt: {orientation: [48.78, 29.04, 155.98], bearing: [69.39, 57.53, 166.06]}
    sift-2pt:    {orientation: [0.82, 0.33, 1.62],     bearing: [1.51, 0.81, 4.06]}
    sift-5pt:    {orientation: [13.91, 5.52, 55.44],   bearing: [30.88, 18.28, 108.94]}
    surf-2pt:    {orientation: [1.48, 0.45, 3.54],     bearing: [2.17, 1.03, 5.62]}
    surf-5pt:    {orientation: [23.90, 9.14, 115.29],  bearing: [44.33, 29.69, 140.24]}
    brisk-2pt:   {orientation: [12.22, 0.80, 98.71],   bearing: [11.93, 1.86, 73.03]}
    brisk-5pt:   {orientation: [43.79, 21.19, 153.06], bearing: [63.78, 50.96, 161.72]}
    minwarping:  {orientation: [10.52, 1.23, 86.91],   bearing: [13.02, 4.02, 64.85]}
counts:
  source: "paper 001 Table 3 (features per image, matches per pair: mean, median)"
  orb500: {features: [500, 500], matches: [262, 258]}
  orb1500: {features: [1500, 1500], matches: [786, 772]}
  sift: {features: [1579, 1586], matches: [914, 903]}
  surf: {features: [1503, 1515], matches: [837, 828]}
  brisk: {features: [623, 591], matches: [337, 317]}
runtime:
  source: "paper 001 Table 10 (homing: extraction of one image + matching + RANSAC), desktop, median / 95%"
  orb500-2pt: [24.5, 41.0]
  orb500-5pt: [156.1, 158.8]
  orb1500-2pt: [62.2, 109.5]
  orb1500-5pt: [225.8, 230.8]
  sift-2pt: [292.5, 342.9]
  sift-5pt: [454.6, 496.3]
  surf-2pt: [465.0, 524.2]
  surf-5pt: [610.6, 661.4]
  brisk-2pt: [46.1, 71.4]
  brisk-5pt: [171.3, 192.9]
  minwarping: [7.8, 7.9]
# issue 12's speed targets, in units of the paper's desktop figure scaled by the in-run MinWarping
# homing time / the paper's 7.8 ms
targets:
  sift-2pt: {fraction: 0.1, of: "paper 001 Table 10 SIFT two-point median 292.5 ms"}
  orb500-2pt: {fraction: 1.0, of: "paper 001 Table 10 ORB-500 two-point median 24.5 ms"}
