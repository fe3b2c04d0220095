ace_add_tests(sim SOURCES cia402_drive_test.cpp ball_pipeline_test.cpp camera_masks_test.cpp sensor_models_test.cpp shots_test.cpp world_test.cpp episode_test.cpp
              DEPS ace_sim ace_test_fixtures)
