exo_library(exo_rt SOURCES clock.cpp latency_histogram.cpp loop_stats.cpp rt_audit.cpp
  rt_settings.cpp
  DEPS exo_core exo_config spdlog::spdlog Threads::Threads ${CMAKE_DL_LIBS})
