// Who may use the dashboard: a browser that only visits some other page
// must not drive the robot through it. Three checks, each against a
// different attack:
//   - Host on every request, against a DNS-rebinding name that points at
//     127.0.0.1 and then reads the page and its /events as its own origin;
//   - Origin, when a browser sends one, naming this very host, against a
//     page of another origin posting to us (text/plain and form posts need
//     no CORS preflight, so the browser would deliver them);
//   - a token made at start and printed in the address, sent back in a
//     header (X-Corvid-Token, which no form can set and a cross-origin
//     fetch cannot send without a preflight we never grant). Every command
//     needs it.
// What a page loads by itself (its script, style, configuration and event
// stream) cannot carry a header, and a token in their URLs would be kept in
// the browser's history and the dashboard's logs: the page trades the token
// once for a session cookie (HttpOnly, SameSite=Strict) that opens only
// those. Cookies are shared by every port of a host, so it is named for the
// port in the browser's address (the Host header): two robots' dashboards
// through `ssh -L 9000:...:8080` and `ssh -L 9001:...:8080` keep theirs apart.
#pragma once

#include "corvid/result.hpp"

#include <string>
#include <vector>

namespace corvid::dashboard {

inline constexpr const char* kTokenHeader = "X-Corvid-Token";

struct RequestGuard {
  std::string token;
  // Names and addresses a Host header may carry (without the port), beside
  // the loopback ones, which are always allowed: ssh -L forwards from any
  // local port.
  std::vector<std::string> hosts;
  // The session cookie's value, also made at start.
  std::string session{};

  // Each returns why the request is refused, or "" when it may pass.
  std::string check_host(const std::string& host_header) const;
  std::string check_origin(const std::string& origin_header, const std::string& host_header) const;
  std::string check_token(const std::string& given) const;
  // A Cookie header holding this dashboard's session, or the token's header.
  std::string check_session(const std::string& host_header, const std::string& cookie_header,
                            const std::string& token_header) const;
  // The Set-Cookie value that hands out the session to a browser that
  // reached the dashboard as `host_header`.
  std::string session_set_cookie(const std::string& host_header) const;
};

// 128 random bits in hex, from the kernel.
Result<std::string> new_token();

// "name:port", "[v6]:port" or "name" -> the name, brackets dropped.
std::string host_name_of(const std::string& host_header);

}  // namespace corvid::dashboard
