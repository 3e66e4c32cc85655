// corvid-log: a robot's experience log on the workstation, in the formats
// robotics tools read (CSV, MCAP), summarised, checked and drawn.
#pragma once

#include <ostream>

namespace corvid {

int corvid_log_main(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace corvid
