# exo_record and exo_replay (issue 9, "Recording and replay"). The file format (recording.cpp)
# knows nothing of DDS; the topic list and the executables use exo_monitor's topic table.
add_library(exo_recording STATIC recording.cpp topic_list.cpp)
target_include_directories(exo_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(exo_recording PUBLIC exo_monitor_lib)
exo_apply_warnings(exo_recording)
exo_executable(exo_record SOURCES record_main.cpp DEPS exo_recording)
exo_executable(exo_replay SOURCES replay_main.cpp DEPS exo_recording)
