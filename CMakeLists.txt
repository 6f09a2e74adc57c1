cmake_minimum_required(VERSION 3.22)
project(exo VERSION 0.1.0 DESCRIPTION "Exoskeleton control over DDS" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(EXO_WERROR "Treat warnings in the project's own code as errors (on in CI)" OFF)
option(EXO_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# ThreadSanitizer: scripts/tsan.sh builds the unit tests of the cross-thread parts with it.
# Not together with EXO_SANITIZE (ASan and TSan cannot share a process).
option(EXO_TSAN "Build everything with ThreadSanitizer" OFF)
option(EXO_BUILD_TESTS "Build the tests" ON)
option(EXO_BUILD_BENCH "Build the benchmarks" ON)
# Areas (folders of common/, tests/unit/ and tests/bench/<area>.cmake) to leave out of this
# build tree, e.g. -DEXO_SKIP_AREAS="learning;spgp" while one of them is being rewritten.
set(EXO_SKIP_AREAS "" CACHE STRING "Library areas to leave out of the build")

if(EXO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12 reports false "may be used uninitialized" inside libstdc++ (std::regex, std::function)
  # when the sanitizers are on; the warning stays on in the normal -Werror build.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()

if(EXO_TSAN)
  if(EXO_SANITIZE)
    message(FATAL_ERROR "EXO_TSAN and EXO_SANITIZE exclude each other: use two build trees")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

include(cmake/ExoTargets.cmake)
include(cmake/ExoIdl.cmake)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
# Before tests/: the experiment tests link exo_experiment_core.
if(EXISTS ${PROJECT_SOURCE_DIR}/tools/CMakeLists.txt AND NOT learning IN_LIST EXO_SKIP_AREAS)
  add_subdirectory(tools)
endif()

if(EXO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
