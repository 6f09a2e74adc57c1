exo_gtest(test_recording SOURCES recording_test.cpp DEPS exo_recording)
