%YAML:1.0
---
camera_id: 2
camera_name: cam2
image_width: 1440
image_height: 1080
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.7391304347826085e+03, 0., 7.1950000000000000e+02, 0.,
       1.7391304347826085e+03, 5.3950000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
rotation: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ -8.3425028303808557e-01, -5.5138594944999653e-01, 0.,
       -2.1480503615902377e-01, 3.2500132147441124e-01,
       -9.2099562294324000e-01, 5.0782404599584940e-01,
       -7.6834085911723593e-01, -3.8957292323696358e-01 ]
translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 1.9298508230749878e+00, 3.9117499051111637e-01,
       3.3358108319405622e+00 ]
