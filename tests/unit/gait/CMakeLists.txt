exo_gtest(test_gait SOURCES oscillators_test.cpp debouncer_test.cpp phase_estimator_test.cpp
  DEPS exo_gait exo_test_alloc)

# The estimator against the simulator's true gait phase, in-process (no DDS, no CAN).
if(TARGET exo_sim_core)
  exo_gtest(test_gait_sim_tracking SOURCES sim_tracking_test.cpp DEPS exo_gait exo_sim_core)
  target_compile_definitions(test_gait_sim_tracking PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# GaitPhaseService::update() allocates nothing: the service built in-process over real DDS
# (shared memory) with the allocation counter armed around update().
if(TARGET exo_service AND TARGET exo_spgp AND EXISTS ${PROJECT_SOURCE_DIR}/services/gait_phase/gait_phase_service.cpp)
  exo_gtest(test_gait_phase_service_alloc
    SOURCES gait_phase_service_alloc_test.cpp
            ${PROJECT_SOURCE_DIR}/services/gait_phase/gait_phase_service.cpp
    DEPS exo_service exo_gait exo_spgp exo_test_alloc exo_test_process)
  target_include_directories(test_gait_phase_service_alloc PRIVATE
    ${PROJECT_SOURCE_DIR}/services/gait_phase ${PROJECT_SOURCE_DIR}/tests/support)
endif()
