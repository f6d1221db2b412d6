%YAML:1.0
---
calibration_time: "Tue 14 May 2024 10:21:07 AM CEST"
image_width: 1242
image_height: 375
# flags:  +fix_k4 +fix_k5
flags: 6144
fisheye_model: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 700., 0., 6.2050000000000000e+02, 0., 701.,
       1.8725000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -1.0000000000000001e-01, 1.0000000000000000e-02,
       1.0000000000000000e-03, -2.0000000000000000e-03, 0. ]
avg_reprojection_error: 2.4012345678901234e-01
image_points: !!opencv-matrix
   rows: 1
   cols: 2
   dt: "2f"
   data: [ 1., 2., 3., 4. ]
