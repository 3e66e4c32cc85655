#include "train_cli.hpp"

#include <iostream>

int main(int argc, char** argv) {
  return corvid::corvid_train_main(argc, argv, std::cout, std::cerr);
}
