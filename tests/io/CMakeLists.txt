ace_add_tests(io SOURCES mcap_test.cpp mcap_diff_test.cpp estop_input_test.cpp can_frame_test.cpp
              in_process_can_bus_test.cpp socket_can_bus_test.cpp cia402_test.cpp dds_test.cpp
              DEPS ace_io ace_msgs_dds ace_test_fixtures)

# The SocketCAN tests on a real kernel CAN stack, where these machines' kernels have none.
ace_add_vm_test(SocketCanOnAKernelWithVcan ace_io_tests SocketCanBus.* io)
