# corvid_core: the computation inside the 0.3 s loop and the learning code.
# No threads, no clocks, no devices; its only I/O is its own file formats.
add_library(corvid_core STATIC
  encoding.cpp
  forward_model.cpp
  actions.cpp
  safety.cpp
  obstacle_memory.cpp
  driven_trail.cpp
  free_space.cpp
  stall_detector.cpp
  reward.cpp
  taught_goal.cpp
  taught_goals_file.cpp
  planner.cpp
  model_file.cpp
  file_io.cpp
  experience_log.cpp
  experience_log_reader.cpp
  dataset.cpp
  metrics.cpp
  statistics.cpp
  trainer.cpp
  model_selection.cpp
  selection_growth.cpp
  retrain_schedule.cpp
  ensemble.cpp
  exploration.cpp
  fault_detection.cpp
  rng.cpp
  base64.cpp
)
target_include_directories(corvid_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(corvid_core PUBLIC Eigen3::Eigen PRIVATE ZLIB::ZLIB corvid_warnings)
