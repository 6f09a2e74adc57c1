# The five-process loop's end-to-end latency (bench_loop_latency.sh: shared memory, UDP) and the
# same chain as function calls in one process (bench_loop_inprocess), docs/performance.md.
if(TARGET exo_trajectory_core AND TARGET exo_gait AND TARGET exo_control AND TARGET exo_sim_core)
  add_executable(bench_loop_inprocess ${CMAKE_CURRENT_LIST_DIR}/bench_loop_inprocess.cpp)
  target_link_libraries(bench_loop_inprocess PRIVATE exo_trajectory_core exo_gait exo_control
    exo_sim_core)
  target_compile_definitions(bench_loop_inprocess PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(bench_loop_inprocess PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  exo_apply_warnings(bench_loop_inprocess)
endif()

# The host's own 1 kHz wake-up latency: the floor under the loop's deadline figures.
if(TARGET exo_rt)
  add_executable(bench_timer_jitter ${CMAKE_CURRENT_LIST_DIR}/bench_timer_jitter.cpp)
  target_link_libraries(bench_timer_jitter PRIVATE exo_rt Threads::Threads)
  set_target_properties(bench_timer_jitter PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  exo_apply_warnings(bench_timer_jitter)
endif()
