ace_add_module(control SOURCES qp_solver.cpp jerk_trajectory.cpp joint_constraints.cpp joint_brake.cpp
               action_mapper.cpp step_planner.cpp collision_check.cpp
               reset_trajectory.cpp
               PUBLIC_DEPS ace_robot Eigen3::Eigen)
