# corvidd: the daemon composes everything below it (corvidctl, its client,
# is in src/corvidctl).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_package(spdlog REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_library(corvid_daemon STATIC config.cpp config_keys.cpp config_keys_safety.cpp config_text.cpp control_protocol.cpp daemon.cpp stop_watcher.cpp model_store.cpp hardware_backend.cpp simulated_backend.cpp log_writer.cpp
                                  training_worker.cpp control_server.cpp taught_goals.cpp manual_drive.cpp control_socket.cpp realtime.cpp
                                  model_load.cpp run_state.cpp watchdog_notifier.cpp)
target_include_directories(corvid_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(corvid_daemon
  PUBLIC corvid_control corvid_sim spdlog::spdlog nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus PkgConfig::LIBSYSTEMD Threads::Threads
          corvid_warnings)

add_executable(corvidd corvidd.cpp)
target_link_libraries(corvidd PRIVATE corvid_daemon CLI11::CLI11 PkgConfig::LIBSYSTEMD corvid_warnings)
install(TARGETS corvidd RUNTIME DESTINATION bin)

# The unit's ExecStopPost=: the stop written after corvidd, however it ended.
add_executable(corvid-stop corvid_stop.cpp)
target_link_libraries(corvid-stop PRIVATE corvid_daemon CLI11::CLI11 corvid_warnings)
install(TARGETS corvid-stop RUNTIME DESTINATION bin)

# corvid.toml(5), generated from the table of keys in config_keys.cpp by the
# corvidd being built, then scdoc (a host tool). The armhf build runs its
# corvidd under the emulator, so the page in the robot's package comes from
# the very binary it documents.
find_program(CORVID_SCDOC scdoc REQUIRED)
set(corvid_toml_man ${CMAKE_CURRENT_BINARY_DIR}/corvid.toml.5)
add_custom_command(OUTPUT ${corvid_toml_man} ${corvid_toml_man}.gz
                   COMMAND ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:corvidd> --config-reference > ${corvid_toml_man}.scd
                   COMMAND ${CORVID_SCDOC} < ${corvid_toml_man}.scd > ${corvid_toml_man}
                   # Debian wants man pages compressed, reproducibly (no name, no time).
                   COMMAND gzip -9nc ${corvid_toml_man} > ${corvid_toml_man}.gz
                   DEPENDS corvidd
                   COMMENT "corvid.toml(5) from corvidd --config-reference")
add_custom_target(corvid_toml_man ALL DEPENDS ${corvid_toml_man}.gz)
install(FILES ${corvid_toml_man}.gz DESTINATION share/man/man5)
