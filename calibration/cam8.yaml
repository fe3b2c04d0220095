%YAML:1.0
---
camera_id: 8
camera_name: cam8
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
   data: [ -2.2076886524280363e-02, 9.9975627583996396e-01, 0.,
       1.1350865371318046e-01, 2.5065285691198351e-03,
       -9.9353384584862192e-01, -9.9329169764657510e-01,
       -2.1934133972831886e-02, -1.1353632525868772e-01 ]
translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 1.5453820566996254e-01, 3.1833234922956433e-01,
       7.0802179970163044e+00 ]
