ace_add_module(control SOURCES qp_solver.cpp jerk_trajectory.cpp joint_constraints.cpp
               PUBLIC_DEPS ace_robot Eigen3::Eigen)
