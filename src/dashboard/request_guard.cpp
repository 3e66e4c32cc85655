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

// Every byte compared, so the time taken does not tell how much matched.
bool same_secret(const std::string& secret, const std::string& given) {
  unsigned diff = given.size() == secret.size() ? 0U : 1U;
  for (std::size_t i = 0; i < secret.size(); ++i) {
    diff |= static_cast<unsigned char>(secret[i]) ^ static_cast<unsigned char>(i < given.size() ? given[i] : 0);
  }
  return diff == 0U && !secret.empty();
}

// The value of cookie `name` in a Cookie header ("a=1; b=2"), or "".
std::string cookie_value(const std::string& header, const std::string& name) {
  std::size_t at = 0;
  while (at < header.size()) {
    const std::size_t end = std::min(header.find(';', at), header.size());
    std::size_t start = at;
    while (start < end && header[start] == ' ') ++start;
    const std::string pair = header.substr(start, end - start);
    if (pair.size() > name.size() && pair.compare(0, name.size(), name) == 0 && pair[name.size()] == '=') {
      return pair.substr(name.size() + 1);
    }
    at = end + 1;
  }
  return "";
}

// "corvid_session_<port>", the port the browser's address names.
std::string session_cookie_for(const std::string& host_header) {
  const auto close = host_header.rfind(']');
  const auto colon = host_header.rfind(':');
  const bool has_port = colon != std::string::npos && (close == std::string::npos || colon > close);
  std::string port = has_port ? host_header.substr(colon + 1) : "80";
  if (port.empty() || port.find_first_not_of("0123456789") != std::string::npos) port = "80";
  return "corvid_session_" + port;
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
  if (same_secret(token, given)) return "";
  return given.empty() ? "no token: open the address corvidctl dashboard printed (it ends in #token=...)"
                       : "wrong token: this dashboard has been restarted since; open the address it printed";
}

std::string RequestGuard::check_session(const std::string& host_header, const std::string& cookie_header,
                                        const std::string& token_header) const {
  const std::string name = session_cookie_for(host_header);
  if (same_secret(session, cookie_value(cookie_header, name))) return "";
  if (!token_header.empty()) return check_token(token_header);
  return cookie_header.find(name + "=") == std::string::npos
             ? "no session: open the address corvidctl dashboard printed (it ends in #token=...)"
             : "stale session: this dashboard has been restarted since; open the address it printed";
}

std::string RequestGuard::session_set_cookie(const std::string& host_header) const {
  return session_cookie_for(host_header) + "=" + session + "; Path=/; HttpOnly; SameSite=Strict";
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
