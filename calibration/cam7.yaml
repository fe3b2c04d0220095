%YAML:1.0
---
camera_id: 7
camera_name: cam7
image_width: 1440
image_height: 1080
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 3.4782608695652170e+03, 0., 7.1950000000000000e+02, 0.,
       3.4782608695652170e+03, 5.3950000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
rotation: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.1671020891426944e-01, 8.5616035881356478e-01, 0.,
       2.1613742845913345e-01, -1.3044333887179077e-01,
       -9.6761001822172754e-01, -8.2842934039231431e-01,
       4.9997397466288895e-01, -2.5244970318253074e-01 ]
translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -6.2041020655240908e-01, 1.2416341708728118e-01,
       8.0951551897737684e+00 ]
