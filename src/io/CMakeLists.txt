ace_add_module(io SOURCES mcap_writer.cpp mcap_reader.cpp mcap_diff.cpp can_frame.cpp can_bus.cpp
               in_process_can_bus.cpp socket_can_bus.cpp canopen.cpp cia402.cpp
               cia402_master.cpp dds.cpp
               PUBLIC_DEPS ace_core fastrtps PRIVATE_DEPS zstd::libzstd_shared)
target_compile_definitions(ace_io PRIVATE ACE_VERSION="${PROJECT_VERSION}")
