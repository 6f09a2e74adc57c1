# exo_learner: online policy learning (PI^2 family) and SPGP intent training over DDS.
# exo_learner_core holds the logic without DDS (planner, intent data, checkpoint) for the tests;
# exo_trajectory_core gives it exo_trajectory's start policy (the same choice from the same file).
if(TARGET exo_learning AND TARGET exo_spgp AND TARGET exo_motion AND TARGET exo_trajectory_core)
  exo_library(exo_learner_core
    SOURCES learner_config.cpp rollout_planner.cpp intent_data.cpp learner_checkpoint.cpp
    DEPS exo_learning exo_spgp exo_motion exo_config exo_trajectory_core Threads::Threads)
  target_include_directories(exo_learner_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  # Offline training from an exo_record file (--train-from): the samples decoded with the
  # IDL's type support, no participant.
  exo_library(exo_learner_offline SOURCES record_input.cpp offline_training.cpp
    DEPS exo_learner_core exo_recording exo_types)
  exo_executable(exo_learner SOURCES main.cpp learner_service.cpp
    DEPS exo_service exo_learner_offline)
endif()
