#pragma once
// Counting replacements of the global operator new/delete (every form), for
// the tests that prove a real-time path allocates nothing. Include this header
// in exactly ONE translation unit of a test executable.
//
// An allocation is counted while alloc::all_threads is true, or on a thread
// whose alloc::this_thread is true (the real-time thread's own allocations,
// whatever the publisher thread does). Define BACKDRIVE_COUNT_EVERY_ALLOCATION
// before including it to start with all_threads = true. Every suite that
// includes it also gets the self-check below: the zero-allocation checks mean
// something only if the counter counts.

#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace backdrive::test::alloc {

#ifdef BACKDRIVE_COUNT_EVERY_ALLOCATION
inline constexpr bool kAllThreadsAtStart = true;
#else
inline constexpr bool kAllThreadsAtStart = false;
#endif

inline std::atomic<long> count{0};
inline std::atomic<bool> all_threads{kAllThreadsAtStart};
inline thread_local bool this_thread = false;

[[gnu::noinline]] inline void note() noexcept {
  if (this_thread || all_threads.load(std::memory_order_relaxed)) count.fetch_add(1, std::memory_order_relaxed);
}
inline void* plain(std::size_t n) {
  note();
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
inline void* aligned(std::size_t n, std::size_t align) {
  note();
  if (align < sizeof(void*)) align = sizeof(void*);
  void* p = nullptr;
  if (posix_memalign(&p, align, n == 0 ? 1 : n) != 0) throw std::bad_alloc();
  return p;
}

}  // namespace backdrive::test::alloc

void* operator new(std::size_t n) { return backdrive::test::alloc::plain(n); }
void* operator new[](std::size_t n) { return backdrive::test::alloc::plain(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  return backdrive::test::alloc::aligned(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return backdrive::test::alloc::aligned(n, static_cast<std::size_t>(a));
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  backdrive::test::alloc::note();
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  backdrive::test::alloc::note();
  return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

TEST(AllocCounter, SeesAnAllocationOnACountingThread) {
  namespace alloc = backdrive::test::alloc;
  const bool all = alloc::all_threads.exchange(false);
  const long before = alloc::count.load();
  alloc::this_thread = true;
  void* probe = ::operator new(16);  // a direct call: never elided
  alloc::this_thread = false;
  ::operator delete(probe);
  alloc::all_threads = all;
  EXPECT_EQ(alloc::count.load() - before, 1);
}
