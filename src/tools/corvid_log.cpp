#include "log_cli.hpp"

#include <iostream>

int main(int argc, char** argv) {
  return corvid::corvid_log_main(argc, argv, std::cout, std::cerr);
}
