ace_add_module(control SOURCES qp_solver.cpp PUBLIC_DEPS Eigen3::Eigen)
