# exo_impedance: the low-level controller (common/control) between DesiredTrajectory and
# JointCommand. The per-cycle logic (ImpedanceCore) is a DDS-free library so that it is
# unit-tested in-process (tests/unit/impedance); the service wires it to DDS.
if(TARGET exo_control AND TARGET exo_service)
  exo_library(exo_impedance_core SOURCES impedance_core.cpp DEPS exo_control exo_config)
  target_include_directories(exo_impedance_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  exo_library(exo_impedance_service SOURCES impedance_service.cpp
    DEPS exo_impedance_core exo_service)
  exo_executable(exo_impedance SOURCES main.cpp DEPS exo_impedance_service)
endif()
