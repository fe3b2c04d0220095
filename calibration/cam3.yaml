%YAML:1.0
---
camera_id: 3
camera_name: cam3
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
   data: [ -8.5746792944145989e-01, 5.1453741358561611e-01, 0.,
       2.1231897721564053e-01, 3.5382599781333601e-01,
       -9.1089396484195750e-01, -4.6868902472052809e-01,
       -7.8106236197375545e-01, -4.1264050311923889e-01 ]
translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.8008809475496563e+00, 7.3360546433161056e-01,
       3.6270446489467694e+00 ]
