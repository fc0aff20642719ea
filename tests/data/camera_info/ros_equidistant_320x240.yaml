image_width: 320
image_height: 240
camera_name: floor_fisheye
camera_matrix:
  rows: 3
  cols: 3
  data: [161.4, 0, 159.2, 0, 161.7, 121.7, 0, 0, 1]
distortion_model: equidistant
distortion_coefficients:
  rows: 1
  cols: 4
  data: [0.041, -0.012, 0.0031, -0.0007]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [128.9, 0, 159.0, 0, 0, 129.2, 121.5, 0, 0, 0, 1, 0]
