# Benchmark cases are an OBJECT library so that their static registrations survive linking into
# both `ace-bench` (Google Benchmark's own main) and `ace-tool bench`.
add_library(ace_bench_cases OBJECT bench/bench_config.cpp bench/physics_bench.cpp bench/mcap_bench.cpp
            bench/robot_bench.cpp bench/collision_bench.cpp bench/sim_bench.cpp
            bench/control_bench.cpp bench/perception_bench.cpp bench/spin_bench.cpp bench/policy_bench.cpp)
target_include_directories(ace_bench_cases PUBLIC bench)
# The known-solution QPs of the solver's tests, shared with its benchmark (header only).
target_include_directories(ace_bench_cases PRIVATE ${PROJECT_SOURCE_DIR}/tests/fixtures)
# The collision benchmark reads the robot's URDF and geometry from the source tree.
target_compile_definitions(ace_bench_cases PRIVATE ACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ace_bench_cases PUBLIC ace_app ace_control ace_policy ace_sim ace_spin Ceres::ceres benchmark::benchmark
                      PRIVATE ace_build_flags)

add_executable(ace-bench $<TARGET_OBJECTS:ace_bench_cases>)
target_link_libraries(ace-bench PRIVATE ace_app ace_control ace_sim ace_spin Ceres::ceres benchmark::benchmark
                      benchmark::benchmark_main ace_build_flags)

# Our QP solver side by side with DAQP, when a DAQP build is given (not packaged in Debian):
# -DACE_DAQP_DIR=<dir with include/daqp/*.h and libdaqp.a>. docs/performance.md says how to get one.
set(ACE_DAQP_DIR "" CACHE PATH "A DAQP build for ace-daqp-side-by-side (empty: not built)")
if(ACE_DAQP_DIR)
  add_executable(ace-daqp-side-by-side bench/daqp_side_by_side.cpp)
  target_include_directories(ace-daqp-side-by-side SYSTEM PRIVATE ${ACE_DAQP_DIR}/include)
  target_include_directories(ace-daqp-side-by-side PRIVATE ${PROJECT_SOURCE_DIR}/tests/fixtures)
  target_link_libraries(ace-daqp-side-by-side PRIVATE ace_control ${ACE_DAQP_DIR}/libdaqp.a m
                        ace_build_flags)
endif()

add_library(ace_tool_commands STATIC ace_tool/json_input.cpp ace_tool/physics_command.cpp
            ace_tool/message_json.cpp ace_tool/log_command.cpp ace_tool/demo_command.cpp
            ace_tool/sim_command.cpp ace_tool/qp_command.cpp
            ace_tool/plan_command.cpp ace_tool/calib_command.cpp
            ace_tool/perception_command.cpp ace_tool/dds_command.cpp
            ace_tool/events_command.cpp ace_tool/spin_command.cpp)
target_include_directories(ace_tool_commands PUBLIC ace_tool)
target_link_libraries(ace_tool_commands PUBLIC ace_app ace_control ace_spin nlohmann_json::nlohmann_json
                      PRIVATE ace_build_flags)

add_executable(ace-tool ace_tool/main.cpp ace_tool/bench_command.cpp dds_sanitizer_options.cpp
               $<TARGET_OBJECTS:ace_bench_cases>)
target_include_directories(ace-tool PRIVATE bench)
target_link_libraries(ace-tool PRIVATE ace_tool_commands ace_sim ace_spin Ceres::ceres CLI11::CLI11
                      benchmark::benchmark ace_build_flags)

add_executable(ace-controller controller/main.cpp dds_sanitizer_options.cpp)
target_link_libraries(ace-controller PRIVATE ace_app CLI11::CLI11 ace_build_flags)
