#include "tests/support/alloc_counter.hpp"

#include <cstdlib>
#include <new>

// What is counted: every heap allocation of the process, whichever way it is asked for
// (operator new, std::malloc / calloc / realloc as Eigen's dynamic storage uses them,
// aligned_alloc, posix_memalign).
//  - Without AddressSanitizer, this file interposes malloc, calloc, realloc, aligned_alloc,
//    posix_memalign and memalign for the whole test executable: each counts and forwards to
//    glibc's own allocator (__libc_malloc ...), so that glibc's free() releases the memory.
//  - With AddressSanitizer or ThreadSanitizer, which own malloc (interposing it here would hand
//  ASan's free()
//    memory it did not allocate), the count comes from ASan's own allocation hook
//    (__sanitizer_install_malloc_and_free_hooks), called for every allocation it serves.
// In both cases operator new allocates through std::malloc and is counted there, once.
// AllocationGuard's self-tests (tests/rt_core/loop/alloc_counter_test.cpp) prove each path counts.

// ThreadSanitizer owns malloc as AddressSanitizer does, and offers the same allocation hook.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define JOINTRIG_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define JOINTRIG_ASAN 1
#endif
#endif

namespace {
std::atomic<std::size_t> g_allocations{0};
// Trivially initialised, so reading it never allocates (not even in a new thread's first call).
thread_local std::size_t t_allocations = 0;

void count() noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  ++t_allocations;
}
}  // namespace

std::size_t jointrig::test::allocation_count() noexcept {
  return g_allocations.load(std::memory_order_relaxed);
}

std::size_t jointrig::test::thread_allocation_count() noexcept {
  return t_allocations;
}

#ifdef JOINTRIG_ASAN

extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void on_malloc(const volatile void* /*p*/, std::size_t /*n*/) {
  count();
}
void on_free(const volatile void* /*p*/) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace

bool jointrig::test::counts_malloc() noexcept {
  return g_hooks_installed != 0;
}

#else  // glibc: interpose the C allocation functions

// glibc's own allocator and the functions interposed on it have these reserved names.
// NOLINTBEGIN(bugprone-reserved-identifier,readability-identifier-naming)
extern "C" {
void* __libc_malloc(std::size_t n) noexcept;
void* __libc_calloc(std::size_t count, std::size_t n) noexcept;
void* __libc_realloc(void* p, std::size_t n) noexcept;
void* __libc_memalign(std::size_t alignment, std::size_t n) noexcept;

void* malloc(std::size_t n) noexcept {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t count_, std::size_t n) noexcept {
  count();
  return __libc_calloc(count_, n);
}
void* realloc(void* p, std::size_t n) noexcept {
  count();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t alignment, std::size_t n) noexcept {
  count();
  return __libc_memalign(alignment, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  count();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) noexcept {
  count();
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return 22;  // EINVAL
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}

bool jointrig::test::counts_malloc() noexcept {
  return true;
}

// NOLINTEND(bugprone-reserved-identifier,readability-identifier-naming)

#endif

namespace {
void* allocate(std::size_t n) {
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}

void* allocate_aligned(std::size_t n, std::align_val_t al) {
  const auto a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (n + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) {
  return allocate(n);
}
void* operator new[](std::size_t n) {
  return allocate(n);
}
void* operator new(std::size_t n, std::align_val_t a) {
  return allocate_aligned(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return allocate_aligned(n, a);
}
// The nothrow forms too (std::stable_sort's temporary buffer uses them): otherwise the library's
// nothrow new allocates through its own operator new while our delete frees with std::free, which
// AddressSanitizer reports as an alloc-dealloc mismatch.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new(std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  const auto a = static_cast<std::size_t>(al);
  return std::aligned_alloc(a, (n + a - 1) / a * a);
}
void* operator new[](std::size_t n, std::align_val_t al, const std::nothrow_t&) noexcept {
  const auto a = static_cast<std::size_t>(al);
  return std::aligned_alloc(a, (n + a - 1) / a * a);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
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
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
