ace_add_tests(app SOURCES config_test.cpp daemon_config_test.cpp can_cycle_test.cpp supervisor_test.cpp controller_telemetry_test.cpp ball_log_test.cpp perception_replay_test.cpp controller_replay_test.cpp gcs_stage_test.cpp sim_log_test.cpp spin_replay_test.cpp
              DEPS ace_app ace_test_fixtures)
