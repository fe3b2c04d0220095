%YAML:1.0
---
camera_id: 6
camera_name: cam6
image_width: 1440
image_height: 1080
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2.3188405797101450e+03, 0., 7.1950000000000000e+02, 0.,
       2.3188405797101450e+03, 5.3950000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
rotation: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ -4.8953299579205012e-01, 8.7198477396733298e-01, 0.,
       3.1284775260745112e-01, 1.7563299513125799e-01,
       -9.3342344876786254e-01, -8.1393103498965291e-01,
       -4.5694157721787892e-01, -3.5877662311013159e-01 ]
translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 3.7478426165868539e-01, -4.1007509874490333e-01,
       8.2172068357817487e+00 ]
