# The pieces of exo_trajectory (services/trajectory): sample conversions, the start-up policy,
# the policy inbox, and the service's update() under the allocation counter.
if(TARGET exo_trajectory_core)
  exo_gtest(test_trajectory_service
    SOURCES samples_test.cpp start_policy_test.cpp service_update_test.cpp
    DEPS exo_trajectory_core exo_test_alloc exo_test_process)
  target_compile_definitions(test_trajectory_service PRIVATE
    EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
