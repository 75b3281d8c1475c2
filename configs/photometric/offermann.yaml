# Paper 000's gantry camera: "a fixed gain ... 5 images using the double exposure mode, successively
# halving the exposure time from 51.2 ms to 0.1 ms", fused with Robertson's method. Modelled as a
# fixed gain and an exposure series around an exposure chosen once per lighting variant (the
# paper's absolute times fit its real radiance; simulated radiance has no absolute scale yet).
# Response, noise and vignetting: assumptions as in fleer.yaml.
description: "paper 000 gantry camera: fixed gain, exposure metered once per variant, 8-bit brackets"
exposure_mode: variant
target_mean: 0.45
meter_exclude_zenith_deg: 0.0
gain_max: 1.0
response: srgb
full_well: 8000.0
read_noise: 6.0
vignetting: poly
vignetting_coeffs: [-0.12]
bits: 8
