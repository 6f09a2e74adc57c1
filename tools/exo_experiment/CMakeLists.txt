# exo_experiment: the paper's experiments in-process (simulator + the services' cores + the
# learner's planner), deterministic per seed. The core is a library for the tests.
if(TARGET exo_learner_core AND TARGET exo_trajectory_core AND TARGET exo_control AND TARGET exo_gait)
  exo_library(exo_experiment_core SOURCES world.cpp scenario.cpp run.cpp distributed.cpp
    DEPS exo_learner_core exo_trajectory_core exo_control exo_gait exo_sim_core exo_motion yaml-cpp)
  target_include_directories(exo_experiment_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  exo_executable(exo_experiment SOURCES main.cpp DEPS exo_experiment_core exo_logging)
  # --distributed runs deploy/demo.sh of this source tree.
  target_compile_definitions(exo_experiment PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
