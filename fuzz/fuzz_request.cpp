// The control-socket request parser: any line from any client gets a
// request or an error message, and never a crash.
#include "control_protocol.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  auto request = corvid::parse_request(line);
  if (!request) {
    if (request.error().empty()) std::abort();
    // The reply must itself be one valid JSON line.
    const std::string reply = corvid::error_reply(request.error());
    if (reply.find('\n') != std::string::npos) std::abort();
    return 0;
  }
  if (request->kind == corvid::RequestKind::set_epsilon && !(request->epsilon >= 0.0F && request->epsilon <= 1.0F)) {
    std::abort();
  }
  if (request->kind == corvid::RequestKind::fault &&
      (request->fault.position < 0 || request->fault.position >= corvid::kSensorCount)) {
    std::abort();
  }
  return 0;
}
