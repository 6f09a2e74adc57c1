# exo_learner's logic without DDS (services/learner: exo_learner_core).
if(TARGET exo_learner_core)
  exo_gtest(test_learner SOURCES planner_test.cpp learner_checkpoint_test.cpp
    learner_config_test.cpp intent_data_test.cpp offline_training_test.cpp
    DEPS exo_learner_offline)
endif()
