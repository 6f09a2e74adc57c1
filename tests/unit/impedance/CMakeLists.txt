# Unit tests of exo_impedance (services/impedance): the DDS-free per-cycle core, its config,
# and the service's update() over in-process DDS.
if(TARGET exo_impedance_service)
  exo_gtest(test_impedance
    SOURCES impedance_core_test.cpp impedance_config_test.cpp impedance_service_test.cpp
    DEPS exo_impedance_service exo_test_alloc exo_test_process
    TIMEOUT 120)
  target_compile_definitions(test_impedance PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
