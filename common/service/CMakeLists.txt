exo_library(exo_service SOURCES status_board.cpp status_publisher.cpp runner.cpp
  systemd_notify.cpp
  DEPS exo_core exo_config exo_logging exo_rt exo_dds exo_types Threads::Threads)
target_compile_definitions(exo_service PRIVATE EXO_VERSION="${PROJECT_VERSION}")
