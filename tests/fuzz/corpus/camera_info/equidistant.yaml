image_width: 1242
image_height: 375
camera_name: fisheye_front
camera_matrix:
  rows: 3
  cols: 3
  data: [318.5, 0, 620.5, 0, 318.1, 187.25, 0, 0, 1]
distortion_model: equidistant
distortion_coefficients:
  rows: 1
  cols: 4
  data: [0.012, -0.004, 0.0006, -0.00005]
