// Counts heap allocations made by this thread between start and stop, by
// replacing the global operator new in the test binary.
#pragma once

#include <cstddef>

namespace corvid::test {

class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  std::size_t count() const;

 private:
  std::size_t start_;
};

}  // namespace corvid::test
