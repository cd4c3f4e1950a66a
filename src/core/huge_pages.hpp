#pragma once
// An allocator for the engine's large hot arrays that asks the kernel for transparent huge pages
// (Linux madvise(MADV_HUGEPAGE); a no-op elsewhere). With 10^5 grains the arrays span tens of
// megabytes and the pair search reads them at random: with 4 KiB pages nearly every candidate
// costs a TLB miss, with 2 MiB pages almost none. Arrays under 2 MiB are allocated as usual; larger
// ones are rounded up to whole 2 MiB pages (at most 2 MiB more per array).
#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace osc {

template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kHugePage) {
      return static_cast<T*>(::operator new(bytes, std::align_val_t{alignof(T)}));
    }
    const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* p = std::aligned_alloc(kHugePage, rounded);
    if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    madvise(p, rounded, MADV_HUGEPAGE);  // advice only: without THP the pages stay small
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < kHugePage) ::operator delete(p, std::align_val_t{alignof(T)});
    else std::free(p);
  }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const noexcept { return true; }
};

// A std::vector whose storage is in huge pages once it is large.
template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace osc
