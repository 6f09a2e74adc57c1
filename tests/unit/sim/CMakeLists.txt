# Unit tests of common/sim (the simulator's physics core), one binary for the library.
# EXO_SOURCE_DIR lets the tests load the shipped profiles and config from the source tree.

# ---- simulator core ----
exo_gtest(test_sim_core
  SOURCES gait_profile_test.cpp simulator_test.cpp ground_truth_log_test.cpp alloc_test.cpp
          cadence_change_test.cpp
  DEPS exo_sim_core
  TIMEOUT 300)
target_compile_definitions(test_sim_core PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# ---- exo_sim's fault schedule (services/sim/fault_schedule.cpp, no DDS) ----
if(EXISTS ${PROJECT_SOURCE_DIR}/services/sim/fault_schedule.cpp)
  exo_gtest(test_sim_faults
    SOURCES fault_schedule_test.cpp ${PROJECT_SOURCE_DIR}/services/sim/fault_schedule.cpp
    DEPS exo_sim_core exo_config)
  target_include_directories(test_sim_faults PRIVATE ${PROJECT_SOURCE_DIR}/services/sim)
endif()
