"""Photometric camera model shared by the simulator and the hardware path: linear radiance in,
8- or 12-bit camera images out (exposure / auto exposure with a gain limit, response curve, shot
and read noise, fisheye vignetting). See :mod:`.sensor` for the image formation steps and
:mod:`.params` for the parameters and presets (``configs/photometric/``)."""

from sim.camera.photometric.params import (
    DEFAULT_PRESET,
    METERED_MODES,
    PhotometricParams,
    photometric_from_dict,
    photometric_preset,
    photometric_preset_names,
)
from sim.camera.photometric.response import (
    apply_response,
    fusion_response,
    invert_response,
    linear_to_srgb,
    load_crf,
    srgb_to_linear,
)
from sim.camera.photometric.sensor import (
    Exposure,
    as_rng,
    check_radiance,
    expose,
    fisheye_zenith,
    frame_exposure,
    panorama_pixel_area,
    panorama_zenith,
    sensor_level,
    settle_exposure,
    vignetting_factor,
)

__all__ = ["DEFAULT_PRESET", "METERED_MODES", "Exposure", "PhotometricParams", "apply_response", "as_rng",
           "check_radiance", "expose", "fisheye_zenith", "frame_exposure", "fusion_response",
           "invert_response", "linear_to_srgb", "load_crf", "panorama_pixel_area", "panorama_zenith",
           "photometric_from_dict", "photometric_preset", "photometric_preset_names", "sensor_level",
           "settle_exposure", "srgb_to_linear", "vignetting_factor"]
