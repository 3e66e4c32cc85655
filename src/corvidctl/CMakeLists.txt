# corvidctl: corvidd's client on its control socket (status, watch, goals,
# drive, models, faults) and the dashboard's launcher. It speaks the protocol
# of src/daemon/control_protocol.hpp and words a blocked report as
# src/daemon/blocked_reports.hpp does: those headers are shared, nothing of
# the daemon is linked.
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)

add_executable(corvidctl corvidctl.cpp corvidctl_views.cpp corvidctl_drive.cpp)
target_include_directories(corvidctl PRIVATE ${PROJECT_SOURCE_DIR}/src/daemon)
target_link_libraries(corvidctl PRIVATE corvid_dashboard CLI11::CLI11 nlohmann_json::nlohmann_json corvid_warnings)
install(TARGETS corvidctl RUNTIME DESTINATION bin)
