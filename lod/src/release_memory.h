// Internal: gives the heap's free pages back to the system between the steps of a long call.
#pragma once

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace tetlod::lod::detail {

/// glibc keeps freed small blocks in its heap, so the resident set of a call that builds many
/// levels one after the other grows by what the earlier ones freed (fragments too small or
/// too scattered to be trimmed from the heap's top). malloc_trim(0) returns every free page
/// (madvise) wherever it lies. Elsewhere a no-op.
inline void releaseFreedMemory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace tetlod::lod::detail
