ace_add_module(core SOURCES config.cpp random.cpp clock.cpp histogram.cpp periodic_timer.cpp crc32.cpp
                realtime.cpp PUBLIC_DEPS yaml-cpp Threads::Threads)
