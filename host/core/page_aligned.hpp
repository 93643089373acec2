// Host memory that an OpenCL CPU device can read in place. CL_MEM_USE_HOST_PTR reads the host's
// memory without a copy only where the pointer is aligned to the device's
// CL_DEVICE_MEM_BASE_ADDR_ALIGN (Device::wrap); elsewhere Intel's CPU runtime copies the whole
// buffer into fresh memory of its own, which cost three times its features kernel
// (docs/opencl.md, "Reading host memory in place"). A large std::vector starts 16 bytes past a
// page boundary, so the probe images are allocated here, on page boundaries, which satisfy every
// device's alignment (tests/device/test_device.cpp).
#pragma once
#include <cstddef>
#include <new>
#include <vector>

namespace pp {

/// Bytes of alignment of every PageAligned allocation: a page.
inline constexpr size_t kPageAlignment = 4096;

/// std::allocator with every allocation on a page boundary.
template <class T> struct PageAligned {
    using value_type = T;
    PageAligned() = default;
    template <class U> PageAligned(const PageAligned<U>&) noexcept {}
    T* allocate(size_t n) {
        return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(kPageAlignment)));
    }
    void deallocate(T* p, size_t) noexcept { ::operator delete(p, std::align_val_t(kPageAlignment)); }
    template <class U> bool operator==(const PageAligned<U>&) const noexcept { return true; }
};

/// Planar RGB probe images, one after another, as the renderer writes and the features read them.
using PixelBuffer = std::vector<float, PageAligned<float>>;

} // namespace pp
