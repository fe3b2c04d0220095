ace_add_module(perception
               SOURCES ball_candidates.cpp ball_pipeline.cpp ball_tracker.cpp camera_model.cpp
                       camera_placement.cpp cmaes.cpp frame_assembler.cpp mask_blobs.cpp
                       mask_packet.cpp mask_receiver.cpp rig_calibration.cpp rig_coverage.cpp
                       triangulator.cpp
               PUBLIC_DEPS ace_core ace_physics Eigen3::Eigen
               PRIVATE_DEPS opencv_core Ceres::ceres)
