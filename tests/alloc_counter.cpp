#include "alloc_counter.hpp"

#include <cstdlib>
#include <new>

namespace {
thread_local std::size_t g_allocations = 0;
thread_local int g_counting = 0;

void* counted_alloc(std::size_t size) {
  if (g_counting > 0) ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t size) {
  return counted_alloc(size);
}
void* operator new[](std::size_t size) {
  return counted_alloc(size);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

namespace corvid::test {

AllocationCounter::AllocationCounter() : start_(g_allocations) {
  ++g_counting;
}
AllocationCounter::~AllocationCounter() {
  --g_counting;
}
std::size_t AllocationCounter::count() const {
  return g_allocations - start_;
}

}  // namespace corvid::test
