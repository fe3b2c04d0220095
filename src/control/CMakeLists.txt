ace_add_module(control SOURCES qp_solver.cpp jerk_trajectory.cpp PUBLIC_DEPS Eigen3::Eigen)
