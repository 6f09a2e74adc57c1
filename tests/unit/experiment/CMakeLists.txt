# exo_experiment's in-process runs (tools/exo_experiment: exo_experiment_core).
if(TARGET exo_experiment_core)
  exo_gtest(test_experiment SOURCES experiment_test.cpp DEPS exo_experiment_core)
  target_compile_definitions(test_experiment PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
