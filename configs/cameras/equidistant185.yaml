# Default panonav camera: ideal equidistant fisheye (r = f * theta), 185 deg field of view,
# upward-facing, image circle filling the 480 x 480 image (DESIGN.md "Camera and panorama pipeline").
model: equidistant
size: [480, 480]      # width, height in pixels
fov_deg: 185.0
description: ideal equidistant fisheye, 185 deg, 480x480
