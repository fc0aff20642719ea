# Bench lens for tests/bench/lens_mounts.sh (made up, not a real calibration).
image_width: 320
image_height: 240
camera_name: lens50
camera_matrix:
  rows: 3
  cols: 3
  data: [343.12, 0, 160.9, 0, 343.8, 120.8, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.15, 0.03, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [343.12, 0, 160.9, 0, 0, 343.8, 120.8, 0, 0, 0, 1, 0]
