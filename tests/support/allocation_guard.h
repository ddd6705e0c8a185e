// AllocationGuard: counts heap allocations in a scope (after Drake's LimitMalloc) to prove loops
// allocate 0.
//
// Usage in a test binary (after Drake's test_utilities/limit_malloc.h):
//
//     #define EIGEN_RUNTIME_NO_MALLOC            // optional, before any Eigen include
//     #include "support/allocation_guard.h"
//     PVSIM_INSTALL_ALLOCATION_COUNTER()        // at global scope, in exactly ONE .cc of the
//     binary
//
//     TEST(FooTest, SteadyStateDoesNotAllocate) {
//       foo.Step();                            // warm-up: lazy allocations happen here
//       pvsim::testing::AllocationGuard guard;
//       foo.Step();
//       EXPECT_EQ(guard.allocations(), 0);
//     }
//
// Why a macro: a program may replace the global allocation functions only once, so the definitions
// cannot live in this header (every test .cc including it would define them). The counter itself is
// an inline variable, shared by every translation unit. On glibc the macro interposes malloc,
// calloc, realloc, memalign, aligned_alloc and posix_memalign, which catches operator new
// (libstdc++ calls malloc), Eigen's aligned_malloc and C code alike; elsewhere it replaces the
// global operator new family only. EIGEN_RUNTIME_NO_MALLOC, when defined, makes the guard also
// switch Eigen's own check off and on (Eigen then asserts on a heap allocation in code compiled
// with eigen_assert enabled); the counter does not depend on it. Counting is process-wide: keep
// other threads quiet inside a guard.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#ifdef EIGEN_RUNTIME_NO_MALLOC
#include <Eigen/Core>
#endif

namespace pvsim::testing {

namespace internal {

/// Allocations counted while at least one guard is alive.
inline std::atomic<long long> allocation_count{0};
/// Number of live guards.
inline std::atomic<int> active_guards{0};
/// Set by the first counted allocation function, so that a guard can tell the counter is installed.
inline std::atomic<bool> counter_installed{false};

/// Called by every installed allocation function.
inline void NoteAllocation() {
  if (active_guards.load(std::memory_order_relaxed) > 0) {
    allocation_count.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace internal

/// Counts the heap allocations made while it is alive (and, with EIGEN_RUNTIME_NO_MALLOC, forbids
/// Eigen's).
class AllocationGuard {
 public:
  AllocationGuard() : start_(internal::allocation_count.load()) {
    internal::active_guards.fetch_add(1);
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(false);
#endif
  }
  ~AllocationGuard() {
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(true);
#endif
    internal::active_guards.fetch_sub(1);
  }
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;

  /// Number of heap allocations since construction.
  long long allocations() const { return internal::allocation_count.load() - start_; }

  /// True once PVSIM_INSTALL_ALLOCATION_COUNTER() is in the binary and has seen an allocation; a
  /// test should check it so that a missing counter cannot pass as "zero allocations".
  static bool counter_installed() {
    // Make one allocation so that the flag is set even if none happened yet.
    void* probe = std::malloc(1);
    std::free(probe);
    delete new char;
    return internal::counter_installed.load();
  }

 private:
  long long start_;
};

}  // namespace pvsim::testing

// AddressSanitizer owns malloc and resolves it while it starts, before an interposed malloc could
// reach glibc's: under ASan the counter is its allocator's malloc hook instead, which sees every
// allocation (malloc, new, Eigen's) just as the interposed functions do.
#if defined(__SANITIZE_ADDRESS__)
#define PVSIM_ALLOCATION_GUARD_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define PVSIM_ALLOCATION_GUARD_UNDER_ASAN 1
#endif
#endif

#if defined(PVSIM_ALLOCATION_GUARD_UNDER_ASAN)

// From <sanitizer/allocator_interface.h>, which GCC's Debian packages do not ship; libasan exports
// it.
extern "C" int __sanitizer_install_malloc_and_free_hooks(
    void (*malloc_hook)(const volatile void* pointer, std::size_t size),
    void (*free_hook)(const volatile void* pointer));

/// Installs a counting malloc hook in ASan's allocator; use once per test binary, at global scope.
#define PVSIM_INSTALL_ALLOCATION_COUNTER()                                                        \
  [[maybe_unused]] static const int pvsim_allocation_hook_installed =                             \
      __sanitizer_install_malloc_and_free_hooks(                                                  \
          [](const volatile void*, std::size_t) {                                                 \
            ::pvsim::testing::internal::counter_installed.store(true, std::memory_order_relaxed); \
            ::pvsim::testing::internal::NoteAllocation();                                         \
          },                                                                                      \
          [](const volatile void*) {}) /* ASan takes the pair only */

#elif defined(__GLIBC__)

extern "C" {
void* __libc_malloc(std::size_t size) noexcept;
void* __libc_calloc(std::size_t count, std::size_t size) noexcept;
void* __libc_realloc(void* pointer, std::size_t size) noexcept;
void* __libc_memalign(std::size_t alignment, std::size_t size) noexcept;
}

/// Interposes glibc's allocation functions with counting ones; use once per test binary, at global
/// scope.
#define PVSIM_INSTALL_ALLOCATION_COUNTER()                                                \
  extern "C" void* malloc(std::size_t size) noexcept {                                    \
    ::pvsim::testing::internal::counter_installed.store(true, std::memory_order_relaxed); \
    ::pvsim::testing::internal::NoteAllocation();                                         \
    return __libc_malloc(size);                                                           \
  }                                                                                       \
  extern "C" void* calloc(std::size_t count, std::size_t size) noexcept {                 \
    ::pvsim::testing::internal::NoteAllocation();                                         \
    return __libc_calloc(count, size);                                                    \
  }                                                                                       \
  extern "C" void* realloc(void* pointer, std::size_t size) noexcept {                    \
    ::pvsim::testing::internal::NoteAllocation();                                         \
    return __libc_realloc(pointer, size);                                                 \
  }                                                                                       \
  extern "C" void* memalign(std::size_t alignment, std::size_t size) noexcept {           \
    ::pvsim::testing::internal::NoteAllocation();                                         \
    return __libc_memalign(alignment, size);                                              \
  }                                                                                       \
  extern "C" void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {      \
    ::pvsim::testing::internal::NoteAllocation();                                         \
    return __libc_memalign(alignment, size);                                              \
  }                                                                                       \
  extern "C" int posix_memalign(void** pointer, std::size_t alignment,                    \
                                std::size_t size) noexcept {                              \
    ::pvsim::testing::internal::NoteAllocation();                                         \
    *pointer = __libc_memalign(alignment, size);                                          \
    return *pointer == nullptr ? 12 /* ENOMEM */ : 0;                                     \
  }                                                                                       \
  static_assert(true, "")

#else

/// Replaces the global operator new with a counting one; use once per test binary, at global scope.
#define PVSIM_INSTALL_ALLOCATION_COUNTER()                                                \
  void* operator new(std::size_t size) {                                                  \
    ::pvsim::testing::internal::counter_installed.store(true, std::memory_order_relaxed); \
    ::pvsim::testing::internal::NoteAllocation();                                         \
    if (void* pointer = std::malloc(size == 0 ? 1 : size)) return pointer;                \
    throw std::bad_alloc();                                                               \
  }                                                                                       \
  void* operator new[](std::size_t size) { return operator new(size); }                   \
  void operator delete(void* pointer) noexcept { std::free(pointer); }                    \
  void operator delete[](void* pointer) noexcept { std::free(pointer); }                  \
  void operator delete(void* pointer, std::size_t) noexcept { std::free(pointer); }       \
  void operator delete[](void* pointer, std::size_t) noexcept { std::free(pointer); }     \
  static_assert(true, "")

#endif
