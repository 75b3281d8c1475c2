# Example Scaramuzza/OCam camera: loads an OCamCalib calib_results.txt (path relative to this file).
# The calibration file is synthetic (a ~176 deg lens on a 640 x 480 sensor), written in exactly the
# format the OCamCalib MATLAB toolbox exports, so a real calibration can replace it.
model: ocam
calib: ocam_example_calib_results.txt
description: synthetic OCamCalib example, 640x480
