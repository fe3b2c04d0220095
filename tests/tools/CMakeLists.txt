# Runs the real ace-tool binary as a user would, through a shell.
ace_add_tests(tools SOURCES physics_cli_test.cpp log_cli_test.cpp sim_cli_test.cpp qp_cli_test.cpp
              plan_cli_test.cpp calib_cli_test.cpp perception_cli_test.cpp
              DEPS ace_physics ace_sim ace_test_fixtures
              nlohmann_json::nlohmann_json opencv_core)
add_dependencies(ace_tools_tests ace-tool)

# Our logs read by the common JavaScript MCAP tooling (npm); skipped without node or registry.
add_test(NAME McapInterop.JavaScriptReadersDecodeEveryMessage
         COMMAND ${PROJECT_SOURCE_DIR}/tools/interop/run_mcap_js_check.sh
                 $<TARGET_FILE:ace-tool> ${CMAKE_BINARY_DIR}/interop)
set_tests_properties(McapInterop.JavaScriptReadersDecodeEveryMessage PROPERTIES
                     LABELS "tools;interop" SKIP_RETURN_CODE 77 TIMEOUT 600)
