// Native only: a software prefetch that stays in the object code.
//
// GCC 12 at -O1 and above deletes some __builtin_prefetch calls in its dead-code pass (tree-dce):
// the collapse's (one address loaded from an index array, a guard or a clamp before it) were
// missing from its parallel loops in the module (objdump; -fno-tree-dce brought them back), and
// _mm_prefetch is the same builtin. An asm volatile statement is
// never deleted; its "m" operand only tells the compiler the address, it loads nothing itself.
#pragma once

#include "../system.h"

PLOC_DETAIL_BEGIN

inline void prefetch(const void* p) {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(p)));
#else
  __builtin_prefetch(p);
#endif
}

PLOC_DETAIL_END
