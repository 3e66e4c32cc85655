// srf02-tool: a bench tool for the person wiring the robot, in the manner of
// i2c-tools: scan the bus for sonars, read one, set a sonar's address.
#pragma once

#include "corvid/drivers/i2c_bus.hpp"

#include <functional>
#include <istream>
#include <memory>
#include <ostream>
#include <string>

namespace corvid {

struct Srf02ToolIo {
  // Opens the named bus; on failure returns nullptr and sets `error`.
  std::function<std::unique_ptr<I2cBus>(const std::string& path, std::string& error)> open_bus;
  // Waits the ranging time (a real sleep in the tool, a clock step in tests).
  std::function<void(int ms)> sleep_ms;
  std::istream* in = nullptr;  // for the confirmation prompt
};

int srf02_tool_main(int argc, const char* const* argv, std::ostream& out, std::ostream& err, const Srf02ToolIo& io);

}  // namespace corvid
