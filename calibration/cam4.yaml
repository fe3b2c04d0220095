%YAML:1.0
---
camera_id: 4
camera_name: cam4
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
   data: [ 9.0722704216182437e-01, 4.2064128895093894e-01, 0.,
       1.9077533992492557e-01, -4.1145876998701719e-01,
       -8.9123871677418742e-01, -3.7489180258687499e-01,
       8.0855586487914599e-01, -4.5353450775293830e-01 ]
translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 1.4722445113282863e+00, 6.6607905639692566e-01,
       3.9017430673570814e+00 ]
