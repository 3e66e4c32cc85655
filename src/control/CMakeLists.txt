# corvid_control: the one control step shared by the daemon and the
# experiment runner.
add_library(corvid_control STATIC control_step.cpp)
target_include_directories(corvid_control PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(corvid_control PUBLIC corvid_drivers corvid_core PRIVATE corvid_warnings)
