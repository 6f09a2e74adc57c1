# The real-time audit (tests/tools/rt_audit_preload.cpp): an LD_PRELOAD library counting the
# allocations, frees and locks of a service's real-time thread, and its own check. Not with the
# sanitizers, which replace malloc themselves.
if(NOT EXO_SANITIZE)
  add_library(rt_audit SHARED rt_audit_preload.cpp)
  target_link_libraries(rt_audit PRIVATE ${CMAKE_DL_LIBS})
  set_target_properties(rt_audit PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
  exo_apply_warnings(rt_audit)

  add_executable(rt_audit_selftest rt_audit_selftest.cpp)
  target_link_libraries(rt_audit_selftest PRIVATE exo_rt Threads::Threads)
  set_target_properties(rt_audit_selftest PROPERTIES RUNTIME_OUTPUT_DIRECTORY
    ${PROJECT_BINARY_DIR}/tests)
  exo_apply_warnings(rt_audit_selftest)
endif()

# A scheduling-noise injector (SCHED_FIFO bursts on every CPU): reproduces a loaded CI
# machine's stalls on a quiet one, for the process tests' load-sensitive bounds.
add_executable(sched_noise sched_noise.cpp)
target_link_libraries(sched_noise PRIVATE Threads::Threads)
set_target_properties(sched_noise PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
exo_apply_warnings(sched_noise)
