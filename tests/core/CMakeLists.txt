ace_add_tests(core SOURCES config_test.cpp random_test.cpp periodic_timer_test.cpp histogram_test.cpp
              thread_queues_test.cpp realtime_test.cpp crc32_test.cpp DEPS ace_core)
