ace_add_tests(control SOURCES qp_solver_test.cpp jerk_trajectory_test.cpp joint_constraints_test.cpp
              action_mapper_test.cpp step_planner_test.cpp collision_check_test.cpp
              reset_trajectory_test.cpp joint_brake_test.cpp
              DEPS ace_control ace_core ace_test_fixtures)
