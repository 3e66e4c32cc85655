#include "request_guard.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/random.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace corvid::dashboard {

namespace {

constexpr std::size_t kTokenBytes = 16;

bool is_loopback_name(const std::string& name) {
  if (name == "localhost") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, name.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24U) == 127U;
  in6_addr v6{};
  return inet_pton(AF_INET6, name.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

}  // namespace

std::string host_name_of(const std::string& host_header) {
  if (!host_header.empty() && host_header.front() == '[') {
    const auto close = host_header.find(']');
    return close == std::string::npos ? host_header : host_header.substr(1, close - 1);
  }
  return host_header.substr(0, host_header.find(':'));
}

std::string RequestGuard::check_host(const std::string& host_header) const {
  std::string name = host_name_of(host_header);
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  if (is_loopback_name(name) || std::find(hosts.begin(), hosts.end(), name) != hosts.end()) return "";
  return "Host \"" + host_header + "\" is not this dashboard's (corvidctl dashboard --allow-host NAME adds one)";
}

std::string RequestGuard::check_origin(const std::string& origin_header, const std::string& host_header) const {
  // No Origin: not a browser's cross-origin request (curl, corvid's tests);
  // the token still has to be right.
  if (origin_header.empty() || origin_header == "http://" + host_header) return "";
  return "a page from " + origin_header + " may not use this dashboard";
}

std::string RequestGuard::check_token(const std::string& given) const {
  // Every byte compared, so the time taken does not tell how much matched.
  unsigned diff = given.size() == token.size() ? 0U : 1U;
  for (std::size_t i = 0; i < token.size(); ++i) {
    diff |= static_cast<unsigned char>(token[i]) ^ static_cast<unsigned char>(i < given.size() ? given[i] : 0);
  }
  if (diff == 0U) return "";
  return given.empty() ? "no token: open the address corvidctl dashboard printed (it ends in #token=...)"
                       : "wrong token: this dashboard has been restarted since; open the address it printed";
}

Result<std::string> new_token() {
  std::uint8_t bytes[kTokenBytes];
  if (getrandom(bytes, sizeof bytes, 0) != static_cast<ssize_t>(sizeof bytes)) {
    return Error{std::string("no token for the dashboard: getrandom: ") + std::strerror(errno)};
  }
  std::string hex;
  for (std::uint8_t b : bytes) {
    char two[3];
    std::snprintf(two, sizeof two, "%02x", b);
    hex += two;
  }
  return hex;
}

}  // namespace corvid::dashboard
