%YAML:1.0
---
calibration_time: "Tue 14 May 2024 10:12:31 CEST"
nr_of_frames: 23
image_width: 640
image_height: 480
board_width: 9
board_height: 6
square_size: 2.5000000000000000e+01
flags: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.5412000000000000e+02, 0., 3.2138000000000000e+02, 0.,
       5.5387000000000000e+02, 2.4216000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -1.8420000000000000e-01, 4.1200000000000000e-02,
       6.0000000000000000e-04, -3.1000000000000000e-04,
       -2.7000000000000000e-03 ]
avg_reprojection_error: 2.1350000000000000e-01
