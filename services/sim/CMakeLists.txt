exo_executable(exo_sim SOURCES main.cpp sim_service.cpp fault_schedule.cpp faulty_bus.cpp
  DEPS exo_service exo_io exo_sim_core exo_can)
target_compile_definitions(exo_sim PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
