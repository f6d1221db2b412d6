%YAML:1.0
---
image_width: 1242
image_height: 375
distortion_model: equidistant
K: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 318.5, 0., 620.5, 0., 318.1, 187.25, 0., 0., 1. ]
D: !!opencv-matrix
   rows: 4
   cols: 1
   dt: d
   data: [ 1.2000000000000000e-02, -4.0000000000000001e-03,
       5.9999999999999995e-04, -5.0000000000000002e-05 ]
