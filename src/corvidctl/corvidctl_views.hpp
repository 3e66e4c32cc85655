// What corvidctl shows a person of corvidd's status (corvidctl_views.cpp).
#pragma once

#include <nlohmann/json.hpp>

#include <ostream>

namespace corvidctl {

// A live view for a terminal over SSH: plain ANSI, one screen per step;
// `s` is the step event, `status` the last status reply.
void draw(const nlohmann::json& s, const nlohmann::json& status);

// `corvidctl status` for a person, in the manner of `systemctl status`: one
// headline, then one labelled line per concern, faults last.
void print_status(const nlohmann::json& s, std::ostream& out);
// goal list's goals, or what a teaching made of its goal.
void print_taught(const nlohmann::json& reply, std::ostream& out);

}  // namespace corvidctl
