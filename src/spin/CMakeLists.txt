ace_add_module(spin SOURCES evt3.cpp raw_file.cpp time_surface.cpp cmax.cpp cmax_worker.cpp spin_config.cpp spin_fusion.cpp ball_centre.cpp gaze.cpp gcs_link.cpp
               PUBLIC_DEPS ace_core ace_perception Eigen3::Eigen)
