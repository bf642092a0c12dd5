// Counts heap allocations in a test program: include this header in exactly one translation unit
// of a test executable (each test file is its own executable here) and it replaces the global
// operator new/delete with versions that count every allocation, on every thread, in
// slamadapt::test::g_allocations, while slamadapt::test::g_counting is set (it is from the start).
// Tests read the counter before and after a steady-state window, or reset it, set g_counting for
// the window and clear it after, to prove a path allocates nothing.
//
// GCC's -Wmismatched-new-delete sees the replaced operator delete (calling free) inlined next to
// `new` expressions and cannot tell that the replaced operator new calls malloc: a false positive,
// silenced for the users of this header.
#pragma once
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

#include <atomic>
#include <cstdlib>
#include <new>

namespace slamadapt::test {
inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{true};

inline void count_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace slamadapt::test

void* operator new(std::size_t size) {
  slamadapt::test::count_allocation();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t al) {
  slamadapt::test::count_allocation();
  const std::size_t a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t al) { return operator new(size, al); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
