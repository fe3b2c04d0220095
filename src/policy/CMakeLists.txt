ace_add_module(policy SOURCES model_based_striker.cpp striker_controller.cpp
               PUBLIC_DEPS ace_control ace_core ace_perception ace_physics ace_robot ace_sim Eigen3::Eigen)
