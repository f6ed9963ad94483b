#include "engine/waves/large_table.hpp"

#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace basintwin::waves::detail {

void* allocate_large_table(std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes >= kLargeTableBytes) {
    const std::size_t size = (bytes + kLargeTableBytes - 1) / kLargeTableBytes * kLargeTableBytes;
    if (void* p = std::aligned_alloc(kLargeTableBytes, size)) {
      madvise(p, size, MADV_HUGEPAGE);  // a hint: refused, the block has 4 KiB pages
      return p;
    }
    throw std::bad_alloc();
  }
#endif
  return ::operator new(bytes);
}

void free_large_table(void* p, std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes >= kLargeTableBytes) {
    std::free(p);
    return;
  }
#endif
  ::operator delete(p);
}

}  // namespace basintwin::waves::detail
