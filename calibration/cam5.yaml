%YAML:1.0
---
camera_id: 5
camera_name: cam5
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
   data: [ 9.9409503854765235e-01, 1.0851292243295992e-01, 0.,
       4.5343794590326156e-02, -4.1539791041030544e-01,
       -9.0850895225028028e-01, -9.8584961465184362e-02,
       9.0314424190812970e-01, -4.1786538942714296e-01 ]
translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 3.7979522851535968e-01, 4.5628505776100092e-01,
       4.0395841550902425e+00 ]
