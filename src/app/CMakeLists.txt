# The built-in default configuration is config/default.yaml, compiled in at configure time.
set(default_yaml ${PROJECT_SOURCE_DIR}/config/default.yaml)
file(READ ${default_yaml} default_config_text)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${default_yaml})
configure_file(default_config.cpp.in ${CMAKE_BINARY_DIR}/generated/default_config.cpp @ONLY)

ace_add_module(app SOURCES config.cpp daemon_config.cpp can_cycle.cpp supervisor.cpp
               controller_messages.cpp controller_recorder.cpp controller_replay.cpp controller_telemetry.cpp daemon.cpp gcs_stage.cpp sim_court.cpp ball_log.cpp perception_replay.cpp perception_stage.cpp sim_log.cpp spin_replay.cpp sim_stats.cpp ${CMAKE_BINARY_DIR}/generated/default_config.cpp
               PUBLIC_DEPS ace_core ace_physics ace_robot ace_control ace_perception ace_sim ace_policy ace_io ace_msgs ace_msgs_dds
               PRIVATE_DEPS PkgConfig::SYSTEMD)
