#include "allocation_counter.h"

#include <cstdlib>
#include <new>

// Every C++ allocation goes through the replaced operator new below. Outside sanitizer
// builds the malloc family is replaced too (forwarding to glibc's __libc_* entry points), so
// C libraries such as NLopt or Ipopt are counted as well; sanitizers own malloc, so there
// only operator new is counted.

namespace {
thread_local std::size_t g_count = 0;
}

namespace vfkit::testing {
std::size_t allocation_count() noexcept { return g_count; }
}  // namespace vfkit::testing

#if defined(__SANITIZE_ADDRESS__)
#define VFKIT_COUNT_NEW() ++g_count
#else
#define VFKIT_COUNT_NEW() (void)0  // counted in malloc
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t size) {
  ++g_count;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  ++g_count;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  ++g_count;
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t align, std::size_t size) {
  ++g_count;
  return __libc_memalign(align, size);
}
void* memalign(std::size_t align, std::size_t size) {
  ++g_count;
  return __libc_memalign(align, size);
}
int posix_memalign(void** out, std::size_t align, std::size_t size) {
  ++g_count;
  *out = __libc_memalign(align, size);
  return *out ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}
#endif

void* operator new(std::size_t size) {
  VFKIT_COUNT_NEW();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  VFKIT_COUNT_NEW();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return operator new(size, std::nothrow);
}
void* operator new(std::size_t size, std::align_val_t align) {
  VFKIT_COUNT_NEW();
  std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
