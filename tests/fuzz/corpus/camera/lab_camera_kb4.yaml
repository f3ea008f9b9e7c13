# The lab camera (config/lab_camera.yaml, MATLAB's Scaramuzza calibration) refitted as an
# OpenCV cv::fisheye (Kannala-Brandt, kb4) model, so OpenCV-side tools can use the same lens.
# Made by FitCameraModel(lab_camera.yaml, kb4, CameraFitOptions{}): least squares over the rays
# of a 4 px pixel grid covering the whole image; tests/calib/camera_fit_test.cc re-fits and checks
# this file. Difference to the Scaramuzza model over every pixel of the image: RMS 0.0078 px,
# max 0.126 px (in the image corners; below 0.019 px within 300 px of the centre). Pixels are
# 0-based.
model: kb4
image_width_px: 800
image_height_px: 600
params:
  fx: 879.84246380970785
  fy: 879.84246991175144
  cx: 475.74976136205066
  cy: 303.84099506346462
  k1: -0.22305830943012855
  k2: -0.075159926760129961
  k3: 0.09051706452788276
  k4: 0.022041182304865126
