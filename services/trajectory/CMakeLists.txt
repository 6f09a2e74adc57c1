# exo_trajectory: RMP trajectories (DesiredTrajectory) per GaitPhase, policies from the learner
# applied at heel strikes, one CycleRecord per leg cycle. The service code is a library so the
# unit tests can drive its pieces (conversions, start-up policy, policy inbox) without a process;
# the gait profile parser of exo_sim_core is linked for the default policy (imitation).
if(TARGET exo_motion AND TARGET exo_sim_core)
  exo_library(exo_trajectory_core SOURCES samples.cpp trajectory_service.cpp
    DEPS exo_service exo_motion exo_sim_core)
  target_include_directories(exo_trajectory_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  exo_executable(exo_trajectory SOURCES main.cpp DEPS exo_trajectory_core)
endif()
