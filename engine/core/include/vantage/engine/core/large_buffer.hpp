// Allocation for the working set's #V² matrices (64 MB at 4,000 vertices).
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <new>
#include <utility>
#include <vector>

namespace vantage::engine {

/// A std::allocator that backs large blocks with transparent huge pages and leaves elements
/// default-initialised. On the virtual machines Vantage runs on, every 4 KB page fault costs
/// 10–15 µs: a value-initialised 64 MB matrix took 240 ms to allocate, more than computing half
/// of it. With 2 MB pages (Linux THP in "madvise" mode, the common default) the same block
/// faults in 32 times. Small blocks go to the ordinary heap.
template <typename T>
struct LargeBlockAllocator {
    using value_type = T;
    static constexpr size_t kHugePage = size_t(2) << 20;
    static constexpr size_t kThreshold = size_t(4) << 20;

    LargeBlockAllocator() = default;
    template <typename U>
    LargeBlockAllocator(const LargeBlockAllocator<U>&) noexcept {}

    T* allocate(size_t count) {
        const size_t bytes = count * sizeof(T);
        if (bytes < kThreshold) return static_cast<T*>(::operator new(bytes));
        const size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
        void* p = std::aligned_alloc(kHugePage, rounded);
        if (!p) throw std::bad_alloc();
        madvise(p, rounded, MADV_HUGEPAGE);  // advice only: without THP this is a no-op
        return static_cast<T*>(p);
    }
    void deallocate(T* p, size_t count) noexcept {
        if (count * sizeof(T) < kThreshold) ::operator delete(p);
        else std::free(p);
    }
    // resize() default-initialises: the matrices are written in full before they are read.
    template <typename U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
    template <typename U>
    bool operator==(const LargeBlockAllocator<U>&) const noexcept { return true; }
};

template <typename T>
using LargeVector = std::vector<T, LargeBlockAllocator<T>>;

}  // namespace vantage::engine
