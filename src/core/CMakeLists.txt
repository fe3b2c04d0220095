ace_add_module(core SOURCES config.cpp random.cpp clock.cpp histogram.cpp periodic_timer.cpp
                realtime.cpp PUBLIC_DEPS yaml-cpp Threads::Threads)
