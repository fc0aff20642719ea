image_width: 320
image_height: 240
camera_name: floor_camera
camera_matrix:
  rows: 3
  cols: 3
  data: [277.1, 0, 161.3, 0, 277.4, 118.2]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.2, 0.05, 0.001, -0.0005, 0]
