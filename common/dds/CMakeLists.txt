# The only library that includes Fast DDS headers (besides the generated types).
exo_library(exo_dds SOURCES dds_config.cpp network_wait.cpp participant.cpp qos.cpp wakeup.cpp
  DEPS exo_core exo_config exo_rt exo_types fastrtps fastcdr spdlog::spdlog)
