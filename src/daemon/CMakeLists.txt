# corvidd and corvidctl: the daemon composes everything below it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_package(spdlog REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

add_library(corvid_daemon STATIC config.cpp control_protocol.cpp daemon.cpp model_store.cpp robot_devices.cpp log_writer.cpp
                                  training_worker.cpp control_server.cpp realtime.cpp
                                  model_load.cpp)
target_include_directories(corvid_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(corvid_daemon
  PUBLIC corvid_control corvid_sim spdlog::spdlog nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus PkgConfig::LIBSYSTEMD Threads::Threads
          corvid_warnings)

add_executable(corvidd corvidd.cpp)
target_link_libraries(corvidd PRIVATE corvid_daemon CLI11::CLI11 PkgConfig::LIBSYSTEMD corvid_warnings)
install(TARGETS corvidd RUNTIME DESTINATION bin)

add_executable(corvidctl corvidctl.cpp)
target_link_libraries(corvidctl PRIVATE corvid_dashboard CLI11::CLI11 nlohmann_json::nlohmann_json corvid_warnings)
install(TARGETS corvidctl RUNTIME DESTINATION bin)
