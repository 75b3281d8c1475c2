"""Camera models of the renderer: the equidistant fisheye and the Scaramuzza/OCam model.

The projection maths lives in the data-contract layer (:mod:`vpr.data.camera_models`) so that image
consumers (the sparse-feature baselines in ``vpr.features``) compute bearing vectors with exactly
the model that rendered the images, without importing ``sim``. This module keeps ``sim``'s public
names.
"""

from vpr.data.camera_models import (
    CameraModel,
    EquidistantFisheye,
    OCamModel,
    mount_to_optical,
    optical_to_mount,
)

__all__ = ["CameraModel", "EquidistantFisheye", "OCamModel", "mount_to_optical", "optical_to_mount"]
