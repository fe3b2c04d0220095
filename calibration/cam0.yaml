%YAML:1.0
---
camera_id: 0
camera_name: cam0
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
   data: [ -5.8464156124490640e-01, -8.1129171379049492e-01, 0.,
       -2.1232504889237613e-01, 1.5300790821080149e-01,
       -9.6514592349437256e-01, 7.8301489032965943e-01,
       -5.6426441954090700e-01, -2.6171233513572678e-01 ]
translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.2529699304476130e+00, 2.8878716810974270e-01,
       8.0825773959344271e+00 ]
