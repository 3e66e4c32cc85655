#include "srf02_tool.hpp"

#include <chrono>
#include <iostream>
#include <thread>

int main(int argc, char** argv) {
  corvid::Srf02ToolIo io;
  io.open_bus = [](const std::string& path, std::string& error) -> std::unique_ptr<corvid::I2cBus> {
    auto bus = std::make_unique<corvid::LinuxI2cBus>(path);
    error = bus->open();
    if (!error.empty()) return nullptr;
    return bus;
  };
  io.sleep_ms = [](int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); };
  io.in = &std::cin;
  return corvid::srf02_tool_main(argc, argv, std::cout, std::cerr, io);
}
