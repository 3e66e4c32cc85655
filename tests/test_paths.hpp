// Where the tests find the source tree and the programs they start.
#pragma once

namespace corvid::test {

// Defined in test_paths.cpp, the one file compiled with these absolute
// paths: on every other compile line they would make each clone's objects
// differ, and a compiler cache shared between clones would never hit.
const char* source_dir();
const char* test_data_dir();
const char* corvidd_path();
const char* corvidctl_path();
const char* corvid_stop_path();

}  // namespace corvid::test
