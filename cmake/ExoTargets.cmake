# Helpers that give every project target the same warnings and include root.
# Generated code (idl/) does not use them: its warnings are not ours to fix.

set(EXO_WARNINGS -Wall -Wextra -Wpedantic -Wconversion -Wshadow)

function(exo_apply_warnings target)
  target_compile_options(${target} PRIVATE ${EXO_WARNINGS})
  if(EXO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# exo_library(NAME SOURCES ... DEPS ...)
function(exo_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/common)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  exo_apply_warnings(${name})
endfunction()

# exo_executable(NAME SOURCES ... DEPS ...): a service or tool binary in bin/.
function(exo_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  exo_apply_warnings(${name})
endfunction()

# exo_gtest(NAME SOURCES ... DEPS ... [LABELS ...]): one GoogleTest binary, each test a CTest test.
function(exo_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  exo_apply_warnings(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  # exo_unit_tests (tests/CMakeLists.txt) builds only these: the sanitizer stage of
  # deploy/test.sh runs the unit tests and need not compile services and process tests.
  if("unit" IN_LIST ARG_LABELS)
    set_property(GLOBAL APPEND PROPERTY EXO_UNIT_TEST_TARGETS ${name})
  endif()
  gtest_discover_tests(${name}
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
    EXTRA_ARGS --gtest_color=no
    DISCOVERY_TIMEOUT 60)
endfunction()
