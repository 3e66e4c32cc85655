find_package(CLI11 REQUIRED)

add_library(corvid_train_cli STATIC train_cli.cpp train_fit.cpp)
target_include_directories(corvid_train_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(corvid_train_cli PUBLIC corvid_core PRIVATE corvid_log_cli corvid_training_threads CLI11::CLI11 corvid_warnings)

add_executable(corvid-train corvid_train.cpp)
target_link_libraries(corvid-train PRIVATE corvid_train_cli corvid_warnings)
install(TARGETS corvid-train RUNTIME DESTINATION bin)

find_package(nlohmann_json REQUIRED)
add_library(corvid_srf02_tool STATIC srf02_tool.cpp)
target_include_directories(corvid_srf02_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(corvid_srf02_tool PUBLIC corvid_drivers PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json
                      corvid_warnings)

add_executable(srf02-tool srf02_tool_main.cpp)
target_link_libraries(srf02-tool PRIVATE corvid_srf02_tool corvid_warnings)
install(TARGETS srf02-tool RUNTIME DESTINATION bin)

# corvid-log: the log on the workstation (CSV, MCAP, summary, plots).
add_library(corvid_log_cli STATIC log_cli.cpp log_frames.cpp mcap_writer.cpp)
target_include_directories(corvid_log_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(corvid_log_cli PUBLIC corvid_core PRIVATE corvid_sim CLI11::CLI11 nlohmann_json::nlohmann_json
                      ZLIB::ZLIB corvid_warnings)
add_executable(corvid-log corvid_log.cpp)
target_link_libraries(corvid-log PRIVATE corvid_log_cli corvid_warnings)
install(TARGETS corvid-log RUNTIME DESTINATION bin)
# Run by corvid-log with /usr/bin/python3: a data file, so that the
# package needs python3 only where plots are drawn (Recommends).
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot-log DESTINATION share/corvid)
