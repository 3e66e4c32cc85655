// The dashboard's --listen address, checked before anything binds.
#pragma once

#include "corvid/result.hpp"

#include <string>

namespace corvid::dashboard {

struct ListenAddress {
  std::string host;  // numeric, as the socket layer wants it
  int port = 0;      // 0: the kernel picks a free port
  bool loopback = false;
};

// "HOST:PORT" with HOST an IPv4 address, "[IPv6]" or "localhost".
Result<ListenAddress> parse_listen_address(const std::string& text);

}  // namespace corvid::dashboard
