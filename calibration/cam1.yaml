%YAML:1.0
---
camera_id: 1
camera_name: cam1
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
   data: [ 4.5787604325419018e-01, -8.8901604541981527e-01, 0.,
       -1.8168069664520051e-01, -9.3572257715873033e-02,
       -9.7889547810400535e-01, 8.7025378682336207e-01,
       4.4821278827368066e-01, -2.0436154958193856e-01 ]
translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 9.3576143809977808e-02, 1.8028952686150612e-01,
       8.0320349743977584e+00 ]
