# Bench lens for tests/bench/lens_mounts.sh (made up, not a real calibration).
image_width: 320
image_height: 240
camera_name: fisheye90
camera_matrix:
  rows: 3
  cols: 3
  data: [160.0, 0, 161.0, 0, 160.3, 119.5, 0, 0, 1]
distortion_model: equidistant
distortion_coefficients:
  rows: 1
  cols: 4
  data: [0.05, -0.01, 0.002, -0.0003]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [160.0, 0, 161.0, 0, 0, 160.3, 119.5, 0, 0, 0, 1, 0]
