# Benchmark cases are an OBJECT library so that their static registrations survive linking into
# both `ace-bench` (Google Benchmark's own main) and `ace-tool bench`.
add_library(ace_bench_cases OBJECT bench/bench_config.cpp bench/physics_bench.cpp bench/mcap_bench.cpp
            bench/robot_bench.cpp bench/collision_bench.cpp bench/sim_bench.cpp
            bench/control_bench.cpp)
target_include_directories(ace_bench_cases PUBLIC bench)
# The known-solution QPs of the solver's tests, shared with its benchmark (header only).
target_include_directories(ace_bench_cases PRIVATE ${PROJECT_SOURCE_DIR}/tests/fixtures)
# The collision benchmark reads the robot's URDF and geometry from the source tree.
target_compile_definitions(ace_bench_cases PRIVATE ACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ace_bench_cases PUBLIC ace_app ace_control benchmark::benchmark
                      PRIVATE ace_build_flags)

add_executable(ace-bench $<TARGET_OBJECTS:ace_bench_cases>)
target_link_libraries(ace-bench PRIVATE ace_app ace_control benchmark::benchmark benchmark::benchmark_main
                      ace_build_flags)

add_library(ace_tool_commands STATIC ace_tool/json_input.cpp ace_tool/physics_command.cpp
            ace_tool/message_json.cpp ace_tool/log_command.cpp ace_tool/demo_command.cpp
            ace_tool/sim_command.cpp ace_tool/qp_command.cpp
            ace_tool/plan_command.cpp)
target_include_directories(ace_tool_commands PUBLIC ace_tool)
target_link_libraries(ace_tool_commands PUBLIC ace_app ace_control nlohmann_json::nlohmann_json
                      PRIVATE ace_build_flags)

add_executable(ace-tool ace_tool/main.cpp ace_tool/bench_command.cpp
               $<TARGET_OBJECTS:ace_bench_cases>)
target_include_directories(ace-tool PRIVATE bench)
target_link_libraries(ace-tool PRIVATE ace_tool_commands CLI11::CLI11 benchmark::benchmark
                      ace_build_flags)
