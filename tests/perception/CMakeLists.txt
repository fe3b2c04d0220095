ace_add_tests(perception
              SOURCES ball_candidates_test.cpp ball_tracker_test.cpp camera_model_test.cpp
                      camera_placement_test.cpp cmaes_test.cpp frame_assembler_test.cpp
                      mask_blobs_test.cpp mask_packet_test.cpp mask_receiver_test.cpp
                      rig_calibration_test.cpp rig_coverage_test.cpp triangulator_test.cpp
              DEPS ace_perception ace_test_fixtures opencv_core opencv_calib3d opencv_imgproc)
