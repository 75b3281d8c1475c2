# Ideal equidistant fisheye at paper 001's camera resolution: an 880-pixel image disc (its Table 3
# counts features on that disc), 185 deg field of view, upward-facing. Pair it with a larger cube
# face (dataset `face_size: 512`) so the rendered detail matches the pixels. Measured on the
# fleer-features presets (baked light): SIFT finds about 990 features per image here against 630 on
# the 480 px image from 128 px faces (paper 001 Table 3: 1579).
model: equidistant
size: [880, 880]      # width, height in pixels
fov_deg: 185.0
description: ideal equidistant fisheye, 185 deg, 880x880 (paper 001 image disc)
