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
