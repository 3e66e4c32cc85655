#include "test_paths.hpp"

namespace corvid::test {

const char* source_dir() {
  return CORVID_SOURCE_DIR;
}
const char* test_data_dir() {
  return CORVID_TEST_DATA_DIR;
}
const char* corvidd_path() {
  return CORVIDD_PATH;
}
const char* corvidctl_path() {
  return CORVIDCTL_PATH;
}
const char* corvid_stop_path() {
  return CORVID_STOP_PATH;
}

}  // namespace corvid::test
