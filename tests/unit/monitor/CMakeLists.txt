exo_gtest(test_monitor SOURCES sample_text_test.cpp discovery_test.cpp DEPS exo_monitor_lib)
