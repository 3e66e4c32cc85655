#include "alloc_counter.hpp"

#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define CORVID_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define CORVID_SANITIZED 1
#endif
#endif

namespace {
// Static TLS in the executable: reading it from inside malloc allocates nothing.
thread_local std::size_t g_heap_calls = 0;
thread_local int g_counting = 0;
}  // namespace

#ifdef CORVID_SANITIZED
// The sanitizers' runtimes own malloc and operator new; they call these
// hooks on every allocation and free instead.
#include <sanitizer/allocator_interface.h>
namespace {
void on_malloc(const volatile void*, std::size_t) {
  if (g_counting > 0) ++g_heap_calls;
}
void on_free(const volatile void* p) {
  if (g_counting > 0 && p != nullptr) ++g_heap_calls;
}
const int g_hooks = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
// glibc's own entry points, which its malloc, calloc, realloc and free
// are aliases of: the test binary's definitions below interpose on every
// library (Eigen, stdio, libserialport, spdlog), operator new included.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) {
  if (g_counting > 0) ++g_heap_calls;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  if (g_counting > 0) ++g_heap_calls;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  if (g_counting > 0) ++g_heap_calls;
  return __libc_realloc(p, size);
}
void free(void* p) {
  if (g_counting > 0 && p != nullptr) ++g_heap_calls;
  __libc_free(p);
}
}
#endif

namespace corvid::test {

AllocationCounter::AllocationCounter() : start_(g_heap_calls) {
  ++g_counting;
}
AllocationCounter::~AllocationCounter() {
  --g_counting;
}
std::size_t AllocationCounter::count() const {
  return g_heap_calls - start_;
}

}  // namespace corvid::test
