#pragma once
// A prefetch hint that survives optimisation. GCC 12 at -O2 takes __builtin_prefetch for a
// statement without effect in some places and drops it (tree DCE removed every prefetch of the
// next event's lines in Engine::advance_to; -fno-tree-dce kept them): on x86 the hint is an
// instruction the compiler must keep.
namespace osc {

inline void prefetch(const void* p) {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(p)));
#else
  __builtin_prefetch(p);
#endif
}

}  // namespace osc
