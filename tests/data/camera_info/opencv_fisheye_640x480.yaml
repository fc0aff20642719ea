%YAML:1.0
---
image_width: 640
image_height: 480
distortion_model: fisheye
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 3.3241000000000000e+02, 0., 3.1872000000000000e+02, 0.,
       3.3266000000000000e+02, 2.4133000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 4
   cols: 1
   dt: d
   data: [ 3.2100000000000000e-02, -8.7000000000000000e-03,
       1.9000000000000000e-03, -3.0000000000000000e-04 ]
rms: 3.0720000000000000e-01
