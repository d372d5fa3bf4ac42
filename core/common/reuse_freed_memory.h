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
  // Blocks up to 32 MiB (glibc's largest mmap threshold on 64-bit before 2.35; a frame's
  // largest temporary is 1024 x 768 x 3 floats, 9.4 MB) from the heap, not mmap; only then
  // the heap's free top kept (a trim threshold alone would pin the mmap threshold at 128 KiB).
  if (mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1) mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace panoptes
