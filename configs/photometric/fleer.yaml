# Paper 001's robot camera (uEye UI-1246LE-M monochrome CMOS, Sunex DSL215 fisheye, 8 bit):
# "A controller adjusted the camera exposure time with the goal of maintaining a constant average
# image brightness"; the topmost 15 deg were left out of the average (footnote 3). Modelled as
# per-frame auto exposure (the controller's settled state) with a gain limit. The response curve,
# noise and vignetting figures are not in the paper: sRGB, a small-pixel CMOS well and read noise
# (per sensor pixel; a panorama pixel averages many of them) and a mild fisheye falloff (70 %
# relative illumination at 90 deg) are assumptions.
description: "paper 001 robot camera: per-frame auto exposure (top 15 deg unmetered), 8 bit"
exposure_mode: auto
target_mean: 0.45
meter_exclude_zenith_deg: 15.0
exposure_min: 1.0e-06
exposure_max: 1.0e+06
gain_max: 4.0
response: srgb
full_well: 8000.0
read_noise: 6.0
vignetting: poly
vignetting_coeffs: [-0.12]
bits: 8
