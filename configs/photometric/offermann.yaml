# Paper 000's gantry camera: "a fixed gain ... 5 images using the double exposure mode, successively
# halving the exposure time from 51.2 ms to 0.1 ms", fused with Robertson's method. Modelled as a
# fixed gain and an exposure series around an exposure metered once per setting and then kept for
# every variant of it (the paper kept its times for every recording; its absolute times fit its
# real radiance, and simulated radiance has no absolute scale across settings, so each setting is
# metered once on its first upright variant). The datasets take 10 brackets (hdr_exposures: 10).
# Response, noise and vignetting: assumptions as in fleer.yaml.
description: "paper 000 gantry camera: fixed gain, exposure metered once per setting, 8-bit brackets"
exposure_mode: setting
target_mean: 0.45
meter_exclude_zenith_deg: 0.0
gain_max: 1.0
response: srgb
full_well: 8000.0
read_noise: 6.0
vignetting: poly
vignetting_coeffs: [-0.12]
bits: 8
