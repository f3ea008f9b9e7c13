# The lab camera: the 800x600 fisheye USB webcam above the board (rbe3001-2021-a).
# MATLAB R2020a fisheyeIntrinsics (Scaramuzza) from the team's calibration session
# (matlab_session.json in the real datasets: mapping_coefficients, distortion_center,
# stretch_matrix), mean reprojection error 0.1630 px on 53 images. The distortion centre is
# converted to 0-based pixels (MATLAB's minus 1); nothing else changes.
# Parameters: a0..a4 of f(rho) = a0 + a2 rho^2 + a3 rho^3 + a4 rho^4 [px^(1-i)], centre cx, cy [px],
# stretch matrix [[c, d], [e, 1]].
model: scaramuzza
image_width_px: 800
image_height_px: 600
params:
  a0: 880.2157293357864
  a2: -0.0006773908341204888
  a3: 2.6109319807089123e-07
  a4: -8.466936624575033e-10
  cx: 475.7495399809116
  cy: 303.84101743762136
  c: 1.0
  d: 0.0
  e: 0.0
