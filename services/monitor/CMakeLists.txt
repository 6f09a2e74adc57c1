# The monitor's pieces as a library, so tests/unit/monitor checks them without a domain.
add_library(exo_monitor_lib STATIC sample_text.cpp topic_tap.cpp discovery.cpp command_line.cpp)
target_include_directories(exo_monitor_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(exo_monitor_lib PUBLIC exo_service)
exo_apply_warnings(exo_monitor_lib)
exo_executable(exo_monitor SOURCES main.cpp DEPS exo_monitor_lib)
