// corvidctl drive (corvidctl_drive.cpp).
#pragma once

#include <string>

namespace corvidctl {

// Drives from the keyboard (or keys piped in, or `keys` when not empty)
// until q or the keys end; 0, or 1 when corvidd refused or did not answer.
// A '.' among keys that are not typed holds the command one beat.
int drive(const std::string& socket, double timeout_s, float speed, const std::string& keys = {});

}  // namespace corvidctl
