// Storage for the arrays a traversal reads (the octree's and the BVH's): a std::vector whose
// allocator asks the kernel for 2 MiB pages (transparent huge pages, madvise) once an array
// reaches that size. A walk's loads are scattered over tens of MB; with 4 KiB pages most of them
// also miss the TLB. Embree does the same for its BVH, so the comparison is like for like
// (docs/results.md: -3% per Dragon frame). Without THP the advice is ignored and nothing changes.
#pragma once
#include <cstddef>
#include <cstdlib>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace octrace {

template <class T>
struct LargePageAllocator {
  using value_type = T;
  static constexpr size_t kPage = size_t{2} << 20;

  LargePageAllocator() = default;
  template <class U>
  LargePageAllocator(const LargePageAllocator<U>&) {}

  T* allocate(size_t n) {
    if (n > static_cast<size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    const size_t bytes = n * sizeof(T);
    if (bytes < kPage) return static_cast<T*>(::operator new(bytes));
    const size_t rounded = (bytes + kPage - 1) / kPage * kPage;
    void* p = std::aligned_alloc(kPage, rounded);
    if (!p) throw std::bad_alloc();
#if defined(MADV_HUGEPAGE)
    madvise(p, rounded, MADV_HUGEPAGE);  // before the first touch: the pages come huge
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t n) {
    if (n * sizeof(T) < kPage) ::operator delete(p);
    else std::free(p);
  }
  /// resize() leaves new elements of trivial types as they are, without zeroing them first:
  /// every builder writes what it sizes, and the .oct loader reads into the arrays from several
  /// threads at once, so the kernel's zeroing of the fresh pages is shared by the cores instead
  /// of done by one memset (at 10M triangles, half of a load's time was that zeroing).
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const LargePageAllocator&, const LargePageAllocator&) { return true; }
};

template <class T>
using LargeArray = std::vector<T, LargePageAllocator<T>>;

}  // namespace octrace
