// Counts the heap calls (malloc, calloc, realloc, free, and operator new and
// delete through them) this thread makes while a counter lives, by
// interposing on glibc's malloc in the test binary (the sanitizers' hooks in
// a sanitized build).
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
