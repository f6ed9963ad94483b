// Internal to engine/waves: an allocator for the wave field's tables of megabytes (the pair
// kernels, their per-entry depth parts and the pair-sum coefficients: 21 MB in F14s). On Linux
// a block of at least kLargeTableBytes is aligned to 2 MiB and marked for transparent huge
// pages (madvise MADV_HUGEPAGE, where the system's policy is `madvise`, Debian's default), so
// that filling it takes one page fault per 2 MiB instead of one per 4 KiB: in a 60 s
// wave-only F14s run the 4 KiB faults were a fifth of the CPU time (bench/RESULTS.md). The
// contents are those of any other allocation; smaller blocks, other systems and a refused
// hint use operator new.
#pragma once

#include <cstddef>
#include <new>

namespace basintwin::waves::detail {

inline constexpr std::size_t kLargeTableBytes = std::size_t{1} << 21;

void* allocate_large_table(std::size_t bytes);
void free_large_table(void* p, std::size_t bytes) noexcept;

template <class T>
struct LargeTableAllocator {
  using value_type = T;
  LargeTableAllocator() = default;
  template <class U>
  LargeTableAllocator(const LargeTableAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(allocate_large_table(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { free_large_table(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const LargeTableAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace basintwin::waves::detail
