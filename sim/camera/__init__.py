"""Camera models (equidistant fisheye, Scaramuzza/OCam) and their configuration files."""

from sim.camera.config import camera_names, load_camera
from sim.camera.models import CameraModel, EquidistantFisheye, OCamModel
from sim.camera.ocam import load_ocam_calib

__all__ = ["CameraModel", "EquidistantFisheye", "OCamModel", "camera_names", "load_camera",
           "load_ocam_calib"]
