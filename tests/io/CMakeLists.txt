ace_add_tests(io SOURCES mcap_test.cpp crc32_test.cpp can_frame_test.cpp
              in_process_can_bus_test.cpp socket_can_bus_test.cpp cia402_test.cpp dds_test.cpp
              DEPS ace_io ace_msgs_dds ace_test_fixtures)

# The SocketCAN tests on a real kernel CAN stack: Debian's kernel with vcan in QEMU
# (tools/can_vm.sh), where these machines' kernels have no CAN. Skipped (77) where QEMU or the
# kernel package cannot be had. The Release tree only: one run is enough, and the VM is slow.
if(NOT ACE_SANITIZE)
  add_test(NAME CanVm.SocketCanOnAKernelWithVcan
           COMMAND ${PROJECT_SOURCE_DIR}/tools/can_vm.sh $<TARGET_FILE:ace_io_tests>
                   --gtest_filter=SocketCanBus.*)
  set_tests_properties(CanVm.SocketCanOnAKernelWithVcan PROPERTIES
                       LABELS "io;vm" SKIP_RETURN_CODE 77 TIMEOUT 900
                       ENVIRONMENT "ACE_VM_DIR=${CMAKE_BINARY_DIR}/can-vm;ACEVM_ENV=ACE_REQUIRE_VCAN;ACE_REQUIRE_VCAN=1;ACEVM_LOG=${CMAKE_BINARY_DIR}/can-vm/console-socketcan.log")
endif()
