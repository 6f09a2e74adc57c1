# Integration tests: real processes over real DDS.

# A process test that runs the services under the real-time audit: RT_AUDIT_LIB is the tool
# (tests/tools), or "" where it is not built (the sanitizer build: ASan replaces malloc), and
# the test then runs without the audit.
function(exo_with_rt_audit target)
  if(TARGET rt_audit)
    target_compile_definitions(${target} PRIVATE RT_AUDIT_LIB="$<TARGET_FILE:rt_audit>")
    add_dependencies(${target} rt_audit)
  else()
    target_compile_definitions(${target} PRIVATE RT_AUDIT_LIB="")
  endif()
endfunction()

# The real-time audit tool checks itself: one allocation, free and lock counted on the audited
# thread, none of another thread's; nothing reported without the tool.
if(TARGET rt_audit)
  add_test(NAME test_rt_audit_selftest COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rt_audit_selftest.sh
    $<TARGET_FILE:rt_audit> $<TARGET_FILE:rt_audit_selftest>)
  set_tests_properties(test_rt_audit_selftest PROPERTIES LABELS integration TIMEOUT 30)
endif()
add_executable(dds_probe dds_probe.cpp)
target_link_libraries(dds_probe PRIVATE exo_dds exo_rt exo_types)
target_include_directories(dds_probe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(dds_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
exo_apply_warnings(dds_probe)

exo_gtest(test_dds_processes SOURCES dds_process_test.cpp DEPS exo_test_process exo_rt
  LABELS integration TIMEOUT 120)
target_compile_definitions(test_dds_processes PRIVATE DDS_PROBE="$<TARGET_FILE:dds_probe>")
add_dependencies(test_dds_processes dds_probe)

add_executable(probe_service probe_service.cpp)
target_link_libraries(probe_service PRIVATE exo_service)
target_include_directories(probe_service PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
set_target_properties(probe_service PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
exo_apply_warnings(probe_service)

exo_gtest(test_service_skeleton SOURCES service_skeleton_test.cpp DEPS exo_test_process exo_rt
  LABELS integration TIMEOUT 120)
target_compile_definitions(test_service_skeleton PRIVATE PROBE_SERVICE="$<TARGET_FILE:probe_service>")
add_dependencies(test_service_skeleton probe_service)

# CAN I/O + simulator over the virtual bus, with a stand-in controller.
add_executable(test_commander test_commander.cpp)
target_link_libraries(test_commander PRIVATE exo_dds exo_rt exo_types)
set_target_properties(test_commander PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
exo_apply_warnings(test_commander)

if(TARGET exo_can_io AND TARGET exo_sim)
  exo_gtest(test_can_io_processes SOURCES can_io_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 300)
  target_compile_definitions(test_can_io_processes PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    TEST_COMMANDER_BIN="$<TARGET_FILE:test_commander>")
  add_dependencies(test_can_io_processes exo_sim exo_can_io test_commander)
endif()

# exo_gait_phase behind exo_sim + exo_can_io, and its IntentModel validation.
if(TARGET exo_gait_phase AND TARGET exo_sim AND TARGET exo_can_io)
  exo_gtest(test_gait_phase_processes SOURCES gait_phase_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types exo_spgp LABELS integration TIMEOUT 120)
  target_compile_definitions(test_gait_phase_processes PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>")
  add_dependencies(test_gait_phase_processes exo_sim exo_can_io exo_gait_phase)
endif()

# exo_gait_phase behind exo_sim + exo_can_io scored against exo_sim's ground-truth CSV: phase and
# frequency error at steady cadence, re-lock after a cadence change, a missed heel strike.
if(TARGET exo_gait_phase AND TARGET exo_sim AND TARGET exo_can_io)
  exo_gtest(test_gait_phase_tracking SOURCES gait_phase_tracking_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 120)
  target_include_directories(test_gait_phase_tracking PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/gait)
  target_compile_definitions(test_gait_phase_tracking PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>")
  add_dependencies(test_gait_phase_tracking exo_sim exo_can_io exo_gait_phase)
endif()

# exo_impedance behind exo_sim + exo_can_io with a stand-in for exo_trajectory: seq matching,
# the hold when DesiredTrajectory stops, exo_can_io's safe state when exo_impedance dies.
add_executable(test_trajectory_source test_trajectory_source.cpp)
target_link_libraries(test_trajectory_source PRIVATE exo_dds exo_rt exo_types)
set_target_properties(test_trajectory_source PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
exo_apply_warnings(test_trajectory_source)

if(TARGET exo_impedance AND TARGET exo_sim AND TARGET exo_can_io)
  exo_gtest(test_impedance_processes SOURCES impedance_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 120)
  target_compile_definitions(test_impedance_processes PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>"
    TEST_TRAJECTORY_SOURCE_BIN="$<TARGET_FILE:test_trajectory_source>"
    EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_impedance_processes exo_sim exo_can_io exo_impedance
    test_trajectory_source)
endif()

if(TARGET exo_trajectory AND TARGET exo_gait_phase AND TARGET exo_sim AND TARGET exo_can_io)
  exo_gtest(test_trajectory_processes SOURCES trajectory_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types exo_trajectory_core LABELS integration
    TIMEOUT 180)
  target_compile_definitions(test_trajectory_processes PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_trajectory_processes exo_sim exo_can_io exo_gait_phase exo_trajectory)
endif()

if(TARGET exo_impedance AND TARGET exo_trajectory AND TARGET exo_gait_phase AND TARGET exo_sim
   AND TARGET exo_can_io AND TARGET exo_learner)
  exo_gtest(test_loop_processes SOURCES loop_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 300)
  target_compile_definitions(test_loop_processes PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>" EXO_LEARNER_BIN="$<TARGET_FILE:exo_learner>"
    EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_loop_processes exo_sim exo_can_io exo_gait_phase exo_trajectory
    exo_impedance exo_learner)
  exo_with_rt_audit(test_loop_processes)
endif()

# The fault campaign (issue 10): each real-time service of the loop stopped for 50 ms, killed
# and restarted; the simulator's ground truth judges the safe state and the resumption.
if(TARGET exo_impedance AND TARGET exo_trajectory AND TARGET exo_gait_phase AND TARGET exo_sim
   AND TARGET exo_can_io)
  exo_gtest(test_fault_campaign SOURCES fault_campaign_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 300)
  target_compile_definitions(test_fault_campaign PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_fault_campaign exo_sim exo_can_io exo_gait_phase exo_trajectory
    exo_impedance)
  exo_with_rt_audit(test_fault_campaign)
endif()

# The bus faults (issue 10): frame loss, damaged frames, EMCY and a drive fault in the loop.
if(TARGET exo_impedance AND TARGET exo_trajectory AND TARGET exo_gait_phase AND TARGET exo_sim
   AND TARGET exo_can_io)
  exo_gtest(test_bus_faults SOURCES bus_fault_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 180)
  target_compile_definitions(test_bus_faults PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_bus_faults exo_sim exo_can_io exo_gait_phase exo_trajectory exo_impedance)
endif()

# exo_learner against a fake trajectory service (policies in, cycle records out).
if(TARGET exo_learner AND TARGET exo_learner_core)
  add_executable(fake_trajectory fake_trajectory.cpp)
  target_link_libraries(fake_trajectory PRIVATE exo_dds exo_types exo_learner_core)
  target_include_directories(fake_trajectory PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/learner)
  set_target_properties(fake_trajectory PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  exo_apply_warnings(fake_trajectory)
  exo_gtest(test_learner_processes SOURCES learner_process_test.cpp
    DEPS exo_test_process exo_learner_core exo_dds exo_types LABELS integration TIMEOUT 120)
  target_compile_definitions(test_learner_processes PRIVATE
    EXO_LEARNER_BIN="$<TARGET_FILE:exo_learner>" FAKE_TRAJECTORY_BIN="$<TARGET_FILE:fake_trajectory>"
    EXO_RECORD_BIN="$<TARGET_FILE:exo_record>")
  add_dependencies(test_learner_processes exo_learner fake_trajectory exo_record)
  target_include_directories(test_learner_processes PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/learner)
endif()

# exo_learner in a second network namespace (veth pair) against sim + the real-time services:
# learning across the link, the loop riding out a link outage, learning resuming; the same with
# a Fast DDS Discovery Server. Needs root (skips otherwise). The timeout includes up to 8 minutes
# of waiting for another closed loop on this machine to finish.
if(TARGET exo_learner AND TARGET exo_impedance AND TARGET exo_trajectory
   AND TARGET exo_gait_phase AND TARGET exo_sim AND TARGET exo_can_io)
  exo_gtest(test_learner_netns SOURCES learner_netns_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 700)
  target_compile_definitions(test_learner_netns PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>" EXO_LEARNER_BIN="$<TARGET_FILE:exo_learner>"
    EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_learner_netns exo_sim exo_can_io exo_gait_phase exo_trajectory
    exo_impedance exo_learner)
endif()

# exo_experiment --distributed: a scenario file over the real processes, end to end.
if(TARGET exo_experiment AND TARGET exo_learner AND TARGET exo_impedance AND TARGET exo_monitor)
  exo_gtest(test_experiment_distributed SOURCES experiment_distributed_test.cpp
    DEPS exo_test_process LABELS integration TIMEOUT 300)
  target_compile_definitions(test_experiment_distributed PRIVATE
    EXO_EXPERIMENT_BIN="$<TARGET_FILE:exo_experiment>"
    EXO_BIN_DIR="$<TARGET_FILE_DIR:exo_sim>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_experiment_distributed exo_experiment exo_sim exo_can_io exo_gait_phase
    exo_trajectory exo_impedance exo_learner exo_monitor)
endif()

# The soak of issue 10, CI-sized: the six services and a CPU hog for a minute, under the
# real-time audit; fails on a dead service, memory growth or an audit finding
# (scripts/soak.sh; the 10-minute run is the script's default, not in CI).
if(TARGET rt_audit AND TARGET exo_learner AND TARGET exo_monitor)
  add_test(NAME test_soak_minute COMMAND ${PROJECT_SOURCE_DIR}/scripts/soak.sh --seconds 60
    --warmup 10 --audit --build ${PROJECT_BINARY_DIR})
  set_tests_properties(test_soak_minute PROPERTIES LABELS integration TIMEOUT 240)
endif()
# A table of broken configuration files for every executable (issue 10): each exits 2 with one
# line naming the key. One CTest test (the table is printed once, for docs/), hence add_test.
if(TARGET exo_sim AND TARGET exo_can_io AND TARGET exo_gait_phase AND TARGET exo_trajectory
   AND TARGET exo_impedance AND TARGET exo_learner AND TARGET exo_monitor
   AND TARGET exo_experiment AND TARGET exo_optimize AND TARGET exo_record AND TARGET exo_replay)
  add_executable(test_config_table config_table_test.cpp)
  target_link_libraries(test_config_table PRIVATE exo_test_process GTest::gtest GTest::gtest_main)
  set_target_properties(test_config_table PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  exo_apply_warnings(test_config_table)
  target_compile_definitions(test_config_table PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>" EXO_LEARNER_BIN="$<TARGET_FILE:exo_learner>"
    EXO_MONITOR_BIN="$<TARGET_FILE:exo_monitor>" EXO_EXPERIMENT_BIN="$<TARGET_FILE:exo_experiment>"
    EXO_OPTIMIZE_BIN="$<TARGET_FILE:exo_optimize>" EXO_RECORD_BIN="$<TARGET_FILE:exo_record>"
    EXO_REPLAY_BIN="$<TARGET_FILE:exo_replay>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_config_table exo_sim exo_can_io exo_gait_phase exo_trajectory
    exo_impedance exo_learner exo_monitor exo_experiment exo_optimize exo_record exo_replay)
  add_test(NAME test_config_table COMMAND test_config_table --gtest_color=no)
  set_tests_properties(test_config_table PROPERTIES LABELS integration TIMEOUT 60)
endif()

# Bad input on every input topic (issue 10): NaN, infinities, out-of-range values, wrong sizes,
# repeated and backward seq into each service; rejections counted, outputs finite and bounded
# (exo_can_io: exo_sim's ground truth), the services running normally afterwards.
if(TARGET exo_gait_phase AND TARGET exo_impedance AND TARGET exo_trajectory AND TARGET exo_sim
   AND TARGET exo_can_io AND TARGET exo_learner)
  exo_gtest(test_hostile_input SOURCES hostile_input_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 120)
  target_compile_definitions(test_hostile_input PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>" EXO_LEARNER_BIN="$<TARGET_FILE:exo_learner>"
    EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_hostile_input exo_sim exo_can_io exo_gait_phase exo_trajectory
    exo_impedance exo_learner)
endif()

# exo_monitor against the running loop (issue 9): list, echo, hz, status, latency.
if(TARGET exo_monitor AND TARGET exo_impedance AND TARGET exo_trajectory AND TARGET exo_gait_phase
   AND TARGET exo_sim AND TARGET exo_can_io)
  foreach(t IN ITEMS monitor)
    exo_gtest(test_${t}_processes SOURCES ${t}_process_test.cpp
      DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 180)
    target_compile_definitions(test_${t}_processes PRIVATE
      EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
      EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
      EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
      EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>"
      EXO_MONITOR_BIN="$<TARGET_FILE:exo_monitor>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_dependencies(test_${t}_processes exo_sim exo_can_io exo_gait_phase exo_trajectory
      exo_impedance exo_monitor)
  endforeach()
  # The same tests with the loop in one network namespace and exo_monitor in another
  # (acceptance 1 of issue 9), and two checks of the UDP side (root; skips otherwise).
  exo_gtest(test_monitor_netns_processes SOURCES monitor_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 240)
  target_compile_definitions(test_monitor_netns_processes PRIVATE EXO_MONITOR_FROM_ANOTHER_HOST=1
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>"
    EXO_MONITOR_BIN="$<TARGET_FILE:exo_monitor>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_monitor_netns_processes exo_sim exo_can_io exo_gait_phase exo_trajectory
    exo_impedance exo_monitor)
endif()

# exo_record and exo_replay (issue 9): a recording of the loop replayed into another domain.
if(TARGET exo_record AND TARGET exo_replay AND TARGET exo_impedance AND TARGET exo_trajectory
   AND TARGET exo_gait_phase AND TARGET exo_sim AND TARGET exo_can_io)
  exo_gtest(test_record_replay_processes SOURCES record_replay_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types exo_recording LABELS integration TIMEOUT 180)
  target_compile_definitions(test_record_replay_processes PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>" EXO_RECORD_BIN="$<TARGET_FILE:exo_record>"
    EXO_REPLAY_BIN="$<TARGET_FILE:exo_replay>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_record_replay_processes exo_sim exo_can_io exo_gait_phase exo_trajectory
    exo_impedance exo_record exo_replay)
endif()

# The two-host deployment as deploy/systemd/install.sh installs it: systemd-analyze verify of
# the units, then every service from its unit (ExecStart, EnvironmentFile, READY=1 order) in
# two network namespaces; the re-arm at start of exo_can_io. Needs root (skips otherwise).
if(TARGET exo_learner AND TARGET exo_impedance AND TARGET exo_trajectory
   AND TARGET exo_gait_phase AND TARGET exo_sim AND TARGET exo_can_io)
  exo_gtest(test_deploy_two_host SOURCES deploy_two_host_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 700)
  target_compile_definitions(test_deploy_two_host PRIVATE
    EXO_BIN_DIR="$<TARGET_FILE_DIR:exo_can_io>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_deploy_two_host exo_sim exo_can_io exo_gait_phase exo_trajectory
    exo_impedance exo_learner)
endif()

# DDS Security on the loop: credentials from deploy/security/make_security.sh, the loop with
# and without security (the latency cost printed), strangers neither read nor command, a
# participant without the JointCommand permission cannot write it, expired and foreign
# certificates refused. Skips without openssl.
if(TARGET exo_impedance AND TARGET exo_trajectory AND TARGET exo_gait_phase AND TARGET exo_sim
   AND TARGET exo_can_io AND TARGET exo_monitor AND TARGET exo_learner)
  exo_gtest(test_security_processes SOURCES security_process_test.cpp
    DEPS exo_test_process exo_dds exo_rt exo_types LABELS integration TIMEOUT 400)
  target_compile_definitions(test_security_processes PRIVATE
    EXO_SIM_BIN="$<TARGET_FILE:exo_sim>" EXO_CAN_IO_BIN="$<TARGET_FILE:exo_can_io>"
    EXO_GAIT_PHASE_BIN="$<TARGET_FILE:exo_gait_phase>"
    EXO_TRAJECTORY_BIN="$<TARGET_FILE:exo_trajectory>"
    EXO_IMPEDANCE_BIN="$<TARGET_FILE:exo_impedance>" EXO_MONITOR_BIN="$<TARGET_FILE:exo_monitor>"
    EXO_LEARNER_BIN="$<TARGET_FILE:exo_learner>" EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_security_processes exo_sim exo_can_io exo_gait_phase exo_trajectory
    exo_impedance exo_monitor exo_learner)
endif()
