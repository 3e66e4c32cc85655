#include "listen_address.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <cstdlib>

namespace corvid::dashboard {

Result<ListenAddress> parse_listen_address(const std::string& text) {
  const std::string usage = "--listen wants HOST:PORT (e.g. 127.0.0.1:8080), got \"" + text + "\"";
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) return Error{usage};
  std::string host = text.substr(0, colon);
  const std::string port_text = text.substr(colon + 1);
  char* end = nullptr;
  const long port = std::strtol(port_text.c_str(), &end, 10);
  if (*end != '\0' || port < 0 || port > 65535 || port_text.find_first_not_of("0123456789") != std::string::npos) {
    return Error{"--listen: \"" + port_text + "\" is not a port (0..65535)"};
  }
  if (host == "localhost") host = "127.0.0.1";
  ListenAddress a;
  a.port = static_cast<int>(port);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    a.host = host.substr(1, host.size() - 2);
    in6_addr v6{};
    if (inet_pton(AF_INET6, a.host.c_str(), &v6) != 1)
      return Error{"--listen: \"" + host + "\" is not an IPv6 address"};
    a.loopback = IN6_IS_ADDR_LOOPBACK(&v6);
    return a;
  }
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) != 1) {
    return Error{"--listen: \"" + host +
                 "\" is not an IPv4 address, [IPv6 address] or localhost (names are not resolved)"};
  }
  a.host = host;
  // All of 127.0.0.0/8 is loopback.
  a.loopback = (ntohl(v4.s_addr) >> 24U) == 127U;
  return a;
}

}  // namespace corvid::dashboard
