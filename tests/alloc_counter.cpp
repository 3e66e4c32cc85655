#include "alloc_counter.hpp"

#include <cstdlib>
#include <new>

#if defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define CORVID_TSAN 1
#endif
#endif

namespace {
thread_local std::size_t g_allocations = 0;
thread_local int g_counting = 0;
}  // namespace

#ifdef CORVID_TSAN
// ThreadSanitizer's runtime owns operator new; it calls these hooks on
// every allocation instead.
#include <sanitizer/allocator_interface.h>
namespace {
void on_malloc(const volatile void*, std::size_t) {
  if (g_counting > 0) ++g_allocations;
}
void on_free(const volatile void*) {}
const int g_hooks = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
namespace {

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
#endif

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
