ace_add_tests(sim SOURCES cia402_drive_test.cpp cia402_socketcan_test.cpp ball_pipeline_test.cpp camera_masks_test.cpp sensor_models_test.cpp shots_test.cpp world_test.cpp episode_test.cpp
              DEPS ace_sim ace_test_fixtures)

# The CiA 402 master against simulated drives through the kernel's CAN stack, in the VM of
# tools/can_vm.sh (see tests/io/CMakeLists.txt).
if(NOT ACE_SANITIZE)
  add_test(NAME CanVm.Cia402OverSocketCan
           COMMAND ${PROJECT_SOURCE_DIR}/tools/can_vm.sh $<TARGET_FILE:ace_sim_tests>
                   --gtest_filter=Cia402OverSocketCan.*)
  set_tests_properties(CanVm.Cia402OverSocketCan PROPERTIES
                       LABELS "sim;vm" SKIP_RETURN_CODE 77 TIMEOUT 900
                       ENVIRONMENT "ACE_VM_DIR=${CMAKE_BINARY_DIR}/can-vm;ACEVM_ENV=ACE_REQUIRE_VCAN;ACE_REQUIRE_VCAN=1;ACEVM_LOG=${CMAKE_BINARY_DIR}/can-vm/console-cia402.log")
endif()
