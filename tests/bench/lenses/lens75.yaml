# Bench lens for tests/bench/lens_mounts.sh (made up, not a real calibration).
image_width: 320
image_height: 240
camera_name: lens75
camera_matrix:
  rows: 3
  cols: 3
  data: [208.51, 0, 156.2, 0, 208.93, 122.6, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.3, 0.08, 0.0005, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [208.51, 0, 156.2, 0, 0, 208.93, 122.6, 0, 0, 0, 1, 0]
