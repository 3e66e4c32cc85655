# corvid_sim: the simulated robot. Its devices sit behind the same I2cBus
# and SerialPort interfaces as the hardware, register by register.
add_library(corvid_sim STATIC
  fake_srf02_bus.cpp
  sim_sabertooth.cpp
)
target_include_directories(corvid_sim PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(corvid_sim PUBLIC corvid_drivers PRIVATE corvid_warnings)
