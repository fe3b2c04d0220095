# Runs the real ace-tool binary as a user would, through a shell.
ace_add_tests(tools SOURCES physics_cli_test.cpp log_cli_test.cpp sim_cli_test.cpp qp_cli_test.cpp
              plan_cli_test.cpp calib_cli_test.cpp perception_cli_test.cpp controller_cli_test.cpp
              events_cli_test.cpp spin_cli_test.cpp
              DEPS ace_physics ace_sim ace_io ace_msgs ace_spin ace_test_fixtures
              nlohmann_json::nlohmann_json opencv_core)
add_dependencies(ace_tools_tests ace-tool ace-controller)

# Our logs read by the common JavaScript MCAP tooling (npm); skipped without node or registry.
add_test(NAME McapInterop.JavaScriptReadersDecodeEveryMessage
         COMMAND ${PROJECT_SOURCE_DIR}/tools/interop/run_mcap_js_check.sh
                 $<TARGET_FILE:ace-tool> ${CMAKE_BINARY_DIR}/interop)
set_tests_properties(McapInterop.JavaScriptReadersDecodeEveryMessage PROPERTIES
                     LABELS "tools;interop" SKIP_RETURN_CODE 77 TIMEOUT 600)

# The systemd unit, checked by systemd's own verifier; skipped without systemd-analyze.
add_test(NAME SystemdUnit.VerifiesAndHasTheRequiredSettings
         COMMAND ${PROJECT_SOURCE_DIR}/tools/check_systemd_unit.sh $<TARGET_FILE:ace-controller>
                 ${CMAKE_BINARY_DIR}/systemd-check)
set_tests_properties(SystemdUnit.VerifiesAndHasTheRequiredSettings PROPERTIES
                     LABELS "tools" SKIP_RETURN_CODE 77 TIMEOUT 60)

# The daemon's 10-minute soak at 1 kHz against cyclictest (ctest -L soak; not run by default).
add_test(NAME ControllerSoak.TenMinutesAtOneKilohertz
         COMMAND ${PROJECT_SOURCE_DIR}/tools/soak_controller.sh $<TARGET_FILE:ace-controller>
                 ${CMAKE_BINARY_DIR}/soak 600)
set_tests_properties(ControllerSoak.TenMinutesAtOneKilohertz PROPERTIES
                     LABELS "soak" TIMEOUT 1200)
