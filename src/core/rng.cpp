#include "corvid/rng.hpp"

#include <cmath>

namespace corvid {

float Rng::normal() {
  // 1 - u keeps the logarithm's argument in (0, 1].
  const float u1 = 1.0F - uniform();
  const float u2 = uniform();
  return std::sqrt(-2.0F * std::log(u1)) * std::cos(6.28318530718F * u2);
}

}  // namespace corvid
