ace_add_module(sim SOURCES camera_masks.cpp rig_masks.cpp event_camera.cpp gcs_event_cameras.cpp gcs_optics.cpp sensor_models.cpp shots.cpp strike.cpp hit_planner.cpp world.cpp episode.cpp
               cia402_drive.cpp
               PUBLIC_DEPS ace_core ace_io ace_perception ace_physics ace_robot ace_spin Eigen3::Eigen)
