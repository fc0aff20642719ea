# Bench lens for tests/bench/lens_mounts.sh (made up, not a real calibration).
image_width: 320
image_height: 240
camera_name: lens60
camera_matrix:
  rows: 3
  cols: 3
  data: [277.13, 0, 162.7, 0, 277.68, 117.4, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.2, 0.05, 0.001, -0.0005, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [277.13, 0, 162.7, 0, 0, 277.68, 117.4, 0, 0, 0, 1, 0]
