# Paper 000's local-feature baseline for place recognition: SIFT and ALIKED + LightGlue matches,
# five-point RANSAC with paper 000's OpenGV threshold (maximum reprojection error 0.0003, at most
# 1000 iterations; paper 001's pose experiments use 3e-5), places scored by the inlier count or by
# the alignment score (Fig. 17 / 20), beside MinWarping. Run it on a dataset with the fisheye format (e.g. fleer-features). Reduced
# (one variant pair per setting and subset, 2x subsampling) so that it finishes in minutes.
name: vpr-features
protocol: vpr
description: "PR AUC of sparse features with inlier vs alignment scoring (paper 000 Fig. 17 / 20)"
seed: 0
format: pano288
methods:
  - name: minwarping-ef
    method: minwarping
    description: "MinWarping, edge filter, compass acceleration 0.3"
    params: {edge_filter: true, compass_fraction: 0.3}
  - {name: sift-5pt-alignment, method: sift-5pt, params: {score: alignment, epsilon: 3.0e-4}}
  - {name: sift-5pt-inliers, method: sift-5pt, params: {score: inliers, epsilon: 3.0e-4}}
  - {name: aliked-lg-5pt-alignment, method: aliked-lg-5pt, params: {score: alignment, epsilon: 3.0e-4}}
  - {name: aliked-lg-5pt-inliers, method: aliked-lg-5pt, params: {score: inliers, epsilon: 3.0e-4}}
vpr:
  split: test
  subsets: null
  subsampling: [2]
  retrieval: {name: exhaustive, method: exhaustive}
  retrieval_k: null
  n_thresholds: 100
  recall_ks: [1, 5, 10]
  similarity_bin: 0.05
  max_pairs_per_setting: 1
