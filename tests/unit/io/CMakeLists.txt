exo_gtest(test_io SOURCES safety_gate_test.cpp DEPS exo_io exo_test_alloc)

# The emulated drives against the real master, in-process on virtual buses.
exo_gtest(test_device_emulator SOURCES device_emulator_test.cpp DEPS exo_io exo_sim_core)
target_compile_definitions(test_device_emulator PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
