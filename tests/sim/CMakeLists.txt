ace_add_tests(sim SOURCES gcs_event_cameras_test.cpp cia402_drive_test.cpp cia402_socketcan_test.cpp ball_pipeline_test.cpp camera_masks_test.cpp event_camera_test.cpp cmax_rendered_test.cpp sensor_models_test.cpp shots_test.cpp world_test.cpp episode_test.cpp hit_planner_test.cpp gaze_tracking_test.cpp
              DEPS ace_sim ace_test_fixtures)

# The CiA 402 master against simulated drives through the kernel's CAN stack.
ace_add_vm_test(Cia402OverSocketCan ace_sim_tests Cia402OverSocketCan.* sim)
