# A noise-free, vignetting-free sRGB camera with per-frame auto exposure (for comparisons that
# should isolate the lighting from the sensor).
description: "ideal camera: auto exposure, sRGB, no noise, no vignetting, 8 bit"
exposure_mode: auto
target_mean: 0.45
meter_exclude_zenith_deg: 15.0
response: srgb
full_well: 0.0
read_noise: 0.0
vignetting: none
bits: 8
