# corvid_sim: the simulated robot. Its devices sit behind the same I2cBus
# and SerialPort interfaces as the hardware, register by register.
add_library(corvid_sim STATIC
  fake_srf02_bus.cpp
  sim_sabertooth.cpp
  world.cpp
  world_file.cpp
  robot.cpp
  safety_tally.cpp
  envelope.cpp
  sim_settings.cpp
  sonar_cone.cpp
)
find_package(tomlplusplus REQUIRED)
target_include_directories(corvid_sim PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(corvid_sim PUBLIC corvid_drivers PRIVATE tomlplusplus::tomlplusplus corvid_warnings)

# A model selection's trainings on threads: the simulator's seeds and a
# workstation's corvid-train fit --jobs (the robot has one core).
find_package(Threads REQUIRED)
add_library(corvid_training_threads STATIC training_threads.cpp)
target_include_directories(corvid_training_threads PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(corvid_training_threads PUBLIC Threads::Threads PRIVATE corvid_warnings)

# The experiment runner drives the shared control step on the simulator.
add_library(corvid_experiment STATIC experiment.cpp experiment_config.cpp experiment_rig.cpp yardstick.cpp collision_probe.cpp learner.cpp compare.cpp compare_markdown.cpp primary_endpoint.cpp fault_experiment.cpp oracle.cpp survey.cpp results_json.cpp results_print.cpp results_protocol.cpp results_yardstick.cpp seed_json.cpp homing_trial.cpp homing_json.cpp teaching_trial.cpp teaching_json.cpp)
target_include_directories(corvid_experiment PUBLIC ${PROJECT_SOURCE_DIR}/include)
find_package(nlohmann_json REQUIRED)
target_compile_definitions(corvid_experiment PRIVATE CORVID_VERSION="${PROJECT_VERSION}")
target_link_libraries(corvid_experiment PUBLIC corvid_sim corvid_control corvid_core corvid_training_threads nlohmann_json::nlohmann_json PRIVATE Threads::Threads corvid_warnings)

find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
# `corvid-sim render`: worlds and reward surveys as PNG files.
add_library(corvid_render STATIC render.cpp render_main.cpp png.cpp)
target_include_directories(corvid_render PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(corvid_render PUBLIC corvid_sim corvid_core PRIVATE CLI11::CLI11 ZLIB::ZLIB corvid_warnings)

add_executable(corvid-sim corvid_sim_main.cpp sim_options.cpp faults_main.cpp)
target_link_libraries(corvid-sim PRIVATE corvid_render corvid_experiment CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads
                      corvid_warnings)
install(TARGETS corvid-sim RUNTIME DESTINATION bin)
