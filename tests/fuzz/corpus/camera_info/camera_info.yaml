image_width: 1242
image_height: 375
camera_name: "front"
camera_matrix:
  rows: 3
  cols: 3
  data: [700, 0, 620.5, 0, 701, 187.25, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1, 0.01, 0.001,
         -0.002, 0]   # k1 k2 p1 p2 k3
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
