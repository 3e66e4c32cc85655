// The 5000 training pairs both RPROP implementations learn: inputs uniform
// in [-1, 1]^22, targets a fixed smooth function of them. Generated once
// into FANN's training-file format and read back by both sides, so they see
// the very same numbers.
#pragma once

#include "corvid/dataset.hpp"

#include <string>

namespace corvid::bench {

inline constexpr int kPairs = 5000;

// Path of the shared file (created on first use).
std::string pairs_file();
Dataset load_pairs();

}  // namespace corvid::bench
