// A process that renders frame after frame (a live view, its benchmark) allocates the same
// many-megabyte temporaries every frame. glibc hands blocks over 128 KiB to mmap and returns
// freed heap tops to the kernel, so each frame's buffers fault in fresh pages: on the project's
// VMs that was 40 % of the fusion's time (perf: exc_page_fault). Called once at the start, the
// freed blocks stay in the heap and the next frame reuses their pages. Elsewhere: a no-op.
#pragma once

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace panoptes {

inline void ReuseFreedMemory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 512 << 20);  // blocks up to 512 MiB from the heap, not mmap
  mallopt(M_TRIM_THRESHOLD, 1 << 30);    // and the heap's free top kept, up to 1 GiB
#endif
}

}  // namespace panoptes
