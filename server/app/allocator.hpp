// The server process keeps the memory it frees (glibc's allocator), instead of handing large
// blocks back to the kernel and faulting them in again at the next request. An upload of a
// 30-channel, 2.9 MB record cost 23.5 to 28.3 ms of server CPU with glibc's defaults, most of
// it page faults on freshly mapped receive buffers and copies, and 14.6 to 17.3 ms with these
// settings (docs/server.md, "The fetch while uploads are written"); a decomposition's parts
// are faulted in the same way (docs/analysis.md). Blocks under 64 MiB come from the heap, and
// up to 256 MiB of free heap is kept before any is returned, per malloc arena (glibc gives
// threads several): more resident memory, bounded by that, for a process that serves requests
// of a few to tens of MB on a machine of gigabytes.
#pragma once

#if __has_include(<malloc.h>)
#include <malloc.h>
#endif

namespace basintwin::server {

inline void keep_freed_memory() {
#if defined(M_MMAP_THRESHOLD) && defined(M_TRIM_THRESHOLD)
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
}

}  // namespace basintwin::server
