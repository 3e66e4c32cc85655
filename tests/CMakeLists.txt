find_package(Catch2 2.13 REQUIRED)

# One binary keeps link time low on 2 cores; each source file is its own
# ctest entry (Catch2's --filenames-as-tags), so a failure names its area.
set(corvid_test_sources
  test_encoding.cpp
  test_forward_model.cpp
  test_actions.cpp
  test_safety.cpp
  test_obstacle_memory.cpp
  test_driven_trail.cpp
  test_governor_evidence.cpp
  test_reward.cpp
  test_taught_goal.cpp
  test_taught_goals_file.cpp
  test_homing.cpp
  test_planner.cpp
  test_planner_reference.cpp
  test_model_file.cpp
  test_model_file_layout.cpp
  test_change_inputs.cpp
  test_three_frames.cpp
  test_daemon_change_inputs.cpp
  test_selection_growth.cpp
  test_experience_log.cpp
  test_dataset.cpp
  test_metrics.cpp
  test_trainer.cpp
  test_rprop_variants.cpp
  test_warm_start.cpp
  test_training_loss.cpp
  test_corvid_train.cpp
  test_srf02.cpp
  test_sabertooth.cpp
  test_sabertooth_safety.cpp
  test_serial_deadman.cpp
  test_serial_deadlines.cpp
  test_srf02_tool.cpp
  test_world.cpp
  test_sonar_cone.cpp
  test_sonar_envelope.cpp
  test_sim_settings.cpp
  test_movers.cpp
  test_safety_tally.cpp
  test_envelope.cpp
  test_standstill.cpp
  test_stall.cpp
  test_oracle.cpp
  test_oracle_timing.cpp
  test_experiment.cpp
  test_daemon.cpp
  test_daemon_blocked.cpp
  test_daemon_taught.cpp
  test_daemon_manual.cpp
  test_daemon_config.cpp
  test_faults_sonar.cpp
  test_faults_bus.cpp
  test_faults_serial.cpp
  test_faults_model.cpp
  test_faults_loop.cpp
  test_faults_leg.cpp
  test_faults_wall.cpp
  test_control_step.cpp
  test_dashboard.cpp
  test_control_socket.cpp
  test_render.cpp
  test_model_store.cpp
  test_daemon_threads.cpp
  test_loop_allocations.cpp
  test_curriculum.cpp
  test_config.cpp
  test_reload.cpp
  test_file_formats.cpp
  test_ensemble.cpp
  test_exploration.cpp
  test_fault_detection.cpp
  test_suspect_reports.cpp
  test_learner.cpp
  test_histogram.cpp
  test_corvid_log.cpp
  test_stuck_bus.cpp
  test_daemon_lifecycle.cpp
  test_arming.cpp
  test_device_lock.cpp
  test_stop_helper.cpp
  test_durable_rename.cpp
  test_yardstick.cpp
  test_teaching.cpp
)
# Compiled eight files to a unit: the test files instantiate the same
# Catch2, Eigen, JSON and spdlog templates, and generating that code once
# per unit instead of once per file cut the test binary's compile from 463
# to 213 CPU seconds (host preset, measured with `time ninja corvid_tests`
# from cold; four presets in scripts/test, on 2 cores). Helpers in a test
# file's anonymous namespace share a unit with seven other files: give
# them names of their own. A file edited recompiles its unit (about 40 s):
# -DCORVID_UNITY_TESTS=OFF while iterating on one test.
# The units are written here rather than by CMake's UNITY_BUILD, whose
# units name each file by its absolute path (until CMake 3.32's
# UNITY_BUILD_RELOCATABLE): every clone's units would differ, and none
# would hit the compiler cache that scripts/test shares between clones.
option(CORVID_UNITY_TESTS "Compile the test binary's files eight to a unit" ON)
set(corvid_test_files test_main.cpp alloc_counter.cpp ${corvid_test_sources})
if(CORVID_UNITY_TESTS)
  set(corvid_test_units "")
  set(unit_text "")
  set(index 0)
  list(LENGTH corvid_test_files count)
  foreach(file IN LISTS corvid_test_files)
    string(APPEND unit_text "#include \"${file}\"\n")
    math(EXPR index "${index} + 1")
    math(EXPR in_unit "${index} % 8")
    if(in_unit EQUAL 0 OR index EQUAL count)
      math(EXPR unit "(${index} - 1) / 8")
      set(unit_path "${CMAKE_CURRENT_BINARY_DIR}/unity/unit_${unit}.cpp")
      # Written only when it changes, so a configure rebuilds nothing.
      file(CONFIGURE OUTPUT "${unit_path}" CONTENT "${unit_text}" @ONLY)
      list(APPEND corvid_test_units "${unit_path}")
      set(unit_text "")
    endif()
  endforeach()
  add_executable(corvid_tests ${corvid_test_units} test_paths.cpp)
else()
  add_executable(corvid_tests ${corvid_test_files} test_paths.cpp)
endif()
target_include_directories(corvid_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(corvid_tests PRIVATE corvid_core corvid_drivers corvid_sim corvid_experiment corvid_daemon corvid_train_cli corvid_log_cli corvid_srf02_tool corvid_dashboard corvid_render ZLIB::ZLIB Catch2::Catch2 Threads::Threads corvid_warnings)
# Absolute paths only on test_paths.cpp's compile line: on the others they
# would make every clone's objects differ for the compiler cache.
set_source_files_properties(test_paths.cpp PROPERTIES
  COMPILE_DEFINITIONS "CORVID_TEST_DATA_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/data\";CORVID_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\";CORVIDD_PATH=\"$<TARGET_FILE:corvidd>\";CORVIDCTL_PATH=\"$<TARGET_FILE:corvidctl>\";CORVID_STOP_PATH=\"$<TARGET_FILE:corvid-stop>\"")
add_dependencies(corvid_tests corvidd corvidctl corvid-stop)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(corvid_tests PRIVATE nlohmann_json::nlohmann_json PkgConfig::CPP_HTTPLIB)
# Under a cross-build the daemon test starts corvidd through the emulator.
string(REPLACE ";" "\\;" corvid_emulator_escaped "${CMAKE_CROSSCOMPILING_EMULATOR}")
# What corvidd itself starts (its stop watcher, corvid-stop) reaches qemu
# through binfmt_misc, without the emulator's -L: QEMU_LD_PREFIX says it.
set(corvid_test_environment "CORVID_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;CORVID_EMULATOR=${corvid_emulator_escaped}")
if(CMAKE_CROSSCOMPILING AND CORVID_CROSS_LIBC)
  string(APPEND corvid_test_environment ";QEMU_LD_PREFIX=${CORVID_CROSS_LIBC}")
endif()

foreach(source IN LISTS corvid_test_sources)
  get_filename_component(stem ${source} NAME_WE)
  string(REGEX REPLACE "^test_" "" area ${stem})
  # test_main.cpp makes a tag that matches nothing fail, and a case that
  # asserts nothing. ~[.]: a file's tag also matches its hidden tests
  # (calibration runs, by hand only), which must not run in the suite.
  # ~[alone]: below.
  add_test(NAME ${area} COMMAND corvid_tests "[#${stem}]~[.]~[alone]")
  set_tests_properties(${area} PROPERTIES ENVIRONMENT "${corvid_test_environment}")
endforeach()
# A case that cannot check what it checks in some preset is an entry of
# its own (tagged [alone] and by its entry's name) that prints "SKIPPED:"
# there: ctest counts it skipped, and scripts/test fails unless
# tests/allowed-skips names it for that preset. Alone, so that the skip
# can hide no other case's failure.
foreach(entry dashboard_streams lifecycle_signals)
  add_test(NAME ${entry} COMMAND corvid_tests "[${entry}]")
  set_tests_properties(${entry} PROPERTIES ENVIRONMENT "${corvid_test_environment}" SKIP_REGULAR_EXPRESSION "SKIPPED: ")
endforeach()

# The dashboard in Debian's chromium, driven by puppeteer-core, which
# scripts/bootstrap installs under build/node; 77 (no browser) is a skip.
if(NOT CMAKE_CROSSCOMPILING)
  find_program(CORVID_NODE node)
  if(CORVID_NODE)
    set(dashboard_browser_command ${CORVID_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/browser_test.cjs)
  else()
    set(dashboard_browser_command sh -c "echo 'dashboard browser test: SKIPPED: node is not installed'; exit 77")
  endif()
  add_test(NAME dashboard_browser
           COMMAND ${dashboard_browser_command} $<TARGET_FILE:corvidd> $<TARGET_FILE:corvidctl> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/dashboard_browser)
  set_tests_properties(dashboard_browser PROPERTIES SKIP_RETURN_CODE 77
                       ENVIRONMENT "NODE_PATH=${PROJECT_SOURCE_DIR}/build/node/node_modules")
endif()

# The systemd unit, verified against the corvidd just built; 77 (no
# systemd-analyze) is a skip.
if(CMAKE_CROSSCOMPILING)
  set(corvid_cross 1)
else()
  set(corvid_cross 0)
endif()
add_test(NAME systemd_unit COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/systemd_unit_test.sh $<TARGET_FILE:corvidd>
                                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/systemd_unit ${corvid_cross})
set_tests_properties(systemd_unit PROPERTIES SKIP_RETURN_CODE 77)

# corvid-log's MCAP read back by @mcap/core (scripts/bootstrap installs it
# under build/node-mcap); 77 (no node or no @mcap/core) is a skip.
if(NOT CMAKE_CROSSCOMPILING)
  if(CORVID_NODE)
    set(mcap_command ${CORVID_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/mcap/read_test.cjs)
  else()
    set(mcap_command sh -c "echo 'mcap test: SKIPPED: node is not installed'; exit 77")
  endif()
  add_test(NAME mcap_export
           COMMAND ${mcap_command} $<TARGET_FILE:corvidd> $<TARGET_FILE:corvid-train> $<TARGET_FILE:corvid-log>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mcap_export)
  set_tests_properties(mcap_export PROPERTIES SKIP_RETURN_CODE 77
                       ENVIRONMENT "NODE_PATH=${PROJECT_SOURCE_DIR}/build/node-mcap/node_modules")
endif()

# The bash completions, sourced and asked as bash asks them on TAB.
add_test(NAME completion COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/completion_test.sh ${PROJECT_SOURCE_DIR})

# Every relative link in the Markdown, and every repository path it names.
add_test(NAME docs_links COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_links_test.py ${PROJECT_SOURCE_DIR})

# scripts/plot-experiment's evaluation paths, from a hand-made paths.json.
add_test(NAME plot_paths COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plot_paths_test.py ${PROJECT_SOURCE_DIR}
                                 ${CMAKE_CURRENT_BINARY_DIR}/plot_paths)

# scripts/deploy end to end against a real sshd on loopback (host only: it
# installs the amd64 package).
if(NOT CMAKE_CROSSCOMPILING)
  # The workstation round trip: pull-log, corvid-train, deploy --model, the gate.
  add_test(NAME workstation COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/workstation_test.sh ${PROJECT_BINARY_DIR}
                                    ${PROJECT_SOURCE_DIR})
  # Every command block of README.md and docs/, run against the simulated
  # robot or named with why it cannot run here (host only: the docs'
  # build/host paths).
  add_test(NAME docs_commands COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_commands_test.py
                                      ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/docs_commands)
  add_test(NAME deploy COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  # Experiment shards with GNU parallel, locally and over SSH to loopback.
  add_test(NAME shards COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/shards_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  # One simulator parameter swept into a curve (scripts/sweep).
  add_test(NAME sweep COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
endif()

# The robot's life on an armhf Debian machine under qemu-system-arm
# (scripts/robot-vm), with this build's package (armhf only: it is the
# robot's package). No qemu-system-arm or no boot fails it.
if(CMAKE_CROSSCOMPILING)
  add_test(NAME robot_vm COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/robot_vm_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                                 ${CMAKE_CROSSCOMPILING_EMULATOR})
  # The VM is one emulated CPU for minutes; the armhf preset runs two tests
  # at a time (CMakePresets.json), so it goes first (COST) and runs beside
  # the rest, which keep to one at a time among themselves as before.
  set_tests_properties(robot_vm PROPERTIES COST 100000)
  get_property(corvid_armhf_tests DIRECTORY PROPERTY TESTS)
  foreach(test IN LISTS corvid_armhf_tests)
    if(NOT test STREQUAL "robot_vm")
      set_property(TEST ${test} APPEND PROPERTY RESOURCE_LOCK corvid_one_at_a_time)
    endif()
  endforeach()
endif()

# The tests that assert the loop kept its period on the wall clock (0 late
# steps natively, tests/real_time_bounds.hpp) never run beside each other
# or beside the heaviest neighbours: deploy installs a package, and
# experiment, faults_leg and shards keep simulators busy. On 2 cores the
# daemon's test at 20 x time (a 15 ms period) had one step of 608 late
# beside deploy, and beside experiment with another simulator running.
# Locked together they still run beside the rest (natively 147 s of the
# suite's 307).
foreach(test daemon dashboard dashboard_streams faults_bus faults_loop faults_model faults_serial faults_sonar deploy experiment
             faults_leg shards sweep docs_commands)
  if(TEST ${test} AND NOT CMAKE_CROSSCOMPILING)
    set_property(TEST ${test} APPEND PROPERTY RESOURCE_LOCK corvid_wall_clock)
  endif()
endforeach()

# Every entry's TIMEOUT is three times its time in this preset as measured
# (tests/test-seconds.txt; scripts/test-times makes it from scripts/test's
# ctest logs), and never under 30 s, so that a hang fails within minutes
# instead of holding CI to its limit, and a slow day does not. An entry
# without a row for this preset stops the configure: add the row.
set(CORVID_TEST_PRESET "host" CACHE STRING "The column of tests/test-seconds.txt that sets this build's test timeouts")
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/test-seconds.txt corvid_time_rows REGEX "^[a-z]")
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/test-seconds.txt corvid_time_header REGEX "^# test ")
string(REGEX REPLACE "[ \t]+" ";" corvid_time_columns "${corvid_time_header}")
list(FIND corvid_time_columns ${CORVID_TEST_PRESET} corvid_time_column)
if(corvid_time_column LESS 2)
  message(FATAL_ERROR "tests/test-seconds.txt has no column for preset ${CORVID_TEST_PRESET}")
endif()
math(EXPR corvid_time_column "${corvid_time_column} - 1")
get_property(corvid_registered_tests DIRECTORY PROPERTY TESTS)
foreach(test IN LISTS corvid_registered_tests)
  set(seconds "")
  foreach(row IN LISTS corvid_time_rows)
    string(REGEX REPLACE "[ \t]+" ";" fields "${row}")
    list(GET fields 0 name)
    if(name STREQUAL test)
      list(GET fields ${corvid_time_column} seconds)
    endif()
  endforeach()
  if(NOT seconds MATCHES "^[0-9]+$")
    message(FATAL_ERROR "tests/test-seconds.txt: no measured time for ${test} in preset ${CORVID_TEST_PRESET}")
  endif()
  math(EXPR timeout "${seconds} * 3")
  if(timeout LESS 30)
    set(timeout 30)
  endif()
  set_tests_properties(${test} PROPERTIES TIMEOUT ${timeout})
endforeach()
