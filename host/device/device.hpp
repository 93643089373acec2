// The one object that talks to OpenCL: platform, device,
// context, queue and a cache of built programs keyed by source hash, build
// options and device. Stages ask it for typed buffers and typed kernels; no
// OpenCL type leaves this folder, and every OpenCL failure leaves it as one
// DeviceError naming the call (exit 3). A Device opened as "reference" has no
// OpenCL at all: stages then run their float64 twins.
#pragma once
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

namespace pp {

/// One OpenCL device as `probeplace devices` lists it.
struct DeviceInfo {
    int index = 0;        ///< position in the flattened list over all platforms
    std::string platform; ///< platform name
    std::string name, vendor, version, driver;
    bool isGpu = false, isCpu = false;
    unsigned computeUnits = 0;
    unsigned long long globalMemory = 0;
    size_t maxWorkGroupSize = 0;
    unsigned long long localMemory = 0; ///< bytes of __local per work-group
    bool fp64 = false;
    /// CL_DEVICE_HOST_UNIFIED_MEMORY: the device reads host memory as it is (a CPU device).
    bool hostUnifiedMemory = false;
    /// CL_DEVICE_MEM_BASE_ADDR_ALIGN in bytes: wrap() reads host memory in place only at such an address.
    size_t baseAddressAlignment = 0;
};

/// Every platform and device; an empty list when there is no ICD or no device.
std::vector<DeviceInfo> listDevices();

namespace detail {
// Opaque OpenCL objects, defined in device.cpp so that no cl:: type is seen outside it.
struct BufferHandle;
struct KernelHandle;
void setBufferArg(KernelHandle& kernel, unsigned index, const BufferHandle* buffer);
void setValueArg(KernelHandle& kernel, unsigned index, const void* value, size_t bytes);
void enqueue(KernelHandle& kernel, size_t items, size_t localSize);
} // namespace detail

/// A device buffer of `count` elements of T. Copies share the buffer.
template <class T> class Buffer {
    static_assert(std::is_trivially_copyable_v<T>, "a device buffer holds plain data");

  public:
    Buffer() = default;
    size_t size() const { return count_; }
    detail::BufferHandle* handle() const { return handle_.get(); }

  private:
    friend class Device;
    Buffer(std::shared_ptr<detail::BufferHandle> h, size_t n) : handle_(std::move(h)), count_(n) {}
    std::shared_ptr<detail::BufferHandle> handle_;
    size_t count_ = 0;
};

namespace detail {
template <class T> struct IsBuffer : std::false_type {};
template <class T> struct IsBuffer<Buffer<T>> : std::true_type {};
// A by-value kernel argument: a scalar or a struct of include/probeplace/shared_types.h.
template <class T>
constexpr bool kValueArg =
    std::is_trivially_copyable_v<T>&& std::is_standard_layout_v<T> && !std::is_pointer_v<T>;
} // namespace detail

/// How many work-items a launch covers (rounded up to a multiple of `local` when set) and
/// the work-group size; 0 leaves the work-group size to the driver.
struct Launch {
    size_t items = 0;
    size_t local = 0;
};

class Device;

/// A kernel with its argument list as a type: Kernel<Buffer<float>, PpGridParams, ...>.
/// run() takes exactly those types in that order, so a missing, swapped or mistyped
/// argument is a compile error rather than a wrong setArg index at run time.
template <class... Args> class Kernel {
    static_assert(((detail::IsBuffer<Args>::value || detail::kValueArg<Args>)&&...),
                  "kernel arguments are Buffer<T> or plain values");

  public:
    /// Builds (or takes from the cache) kernels/<file>'s kernel `name` with `options`.
    Kernel(Device& device, const std::string& file, const std::string& name, const std::string& options = "");

    template <class... Given> void run(Launch launch, const Given&... args) {
        static_assert(sizeof...(Given) == sizeof...(Args), "wrong number of kernel arguments");
        static_assert((std::is_same_v<Given, Args> && ...), "kernel argument of the wrong type");
        if (launch.items == 0) return;
        unsigned index = 0;
        (set(index++, args), ...);
        detail::enqueue(*handle_, launch.items, launch.local);
    }

  private:
    template <class T> void set(unsigned index, const Buffer<T>& b) {
        detail::setBufferArg(*handle_, index, b.handle());
    }
    template <class T> void set(unsigned index, const T& value) {
        detail::setValueArg(*handle_, index, &value, sizeof value);
    }
    std::shared_ptr<detail::KernelHandle> handle_;
};

class Device {
  public:
    /// Opens the device a selector names: "cpu", "gpu", an index, a name substring
    /// (case-insensitive, device or platform name) or "reference". Empty: PROBEPLACE_DEVICE,
    /// else the first GPU, else the first device. Throws DeviceError when none fits.
    static std::shared_ptr<Device> open(const std::string& selector = "");
    ~Device();

    bool isReference() const { return reference_; }
    /// "reference (float64 C++)" or "NAME (PLATFORM, VERSION)".
    std::string description() const;
    const DeviceInfo& info() const { return info_; }

    /// Builds kernels/<file> with options (and -cl-std=CL1.2) once per (source hash, options,
    /// device) and returns its kernel `name`; Kernel<...> is the typed way in. A build failure
    /// throws DeviceError with the file, the options and the build log. Built programs are
    /// also kept on disk as the driver's binaries (PROBEPLACE_KERNEL_CACHE, else
    /// ~/.cache/probeplace/kernels; "off" for none), so that the next run skips the driver's
    /// front end.
    std::shared_ptr<detail::KernelHandle> kernel(const std::string& file, const std::string& name,
                                                 const std::string& options = "");

    /// A device buffer holding a copy of host data (read-only for kernels), or uninitialised.
    template <class T> Buffer<T> upload(const T* data, size_t count) {
        return {uploadBytes(data, count * sizeof(T)), count};
    }
    template <class T> Buffer<T> upload(const std::vector<T>& v) { return upload(v.data(), v.size()); }
    template <class T> Buffer<T> allocate(size_t count) { return {allocateBytes(count * sizeof(T)), count}; }
    /// A read-only buffer of host data that must stay unchanged while kernels use it: a device
    /// that shares host memory (hostUnifiedMemory, a CPU device) reads it in place
    /// (CL_MEM_USE_HOST_PTR) where data is aligned to its baseAddressAlignment (PixelBuffer's
    /// memory is); any other case gets a copy written now, as upload() does, which is what a
    /// driver does with such memory anyway (Intel's CPU runtime copies a misaligned host
    /// pointer), so that no driver's cache of the host memory nor its alignment rules can matter.
    template <class T> Buffer<T> wrap(const T* data, size_t count) {
        return {wrapBytes(data, count * sizeof(T)), count};
    }
    /// Copies the first `count` elements of a buffer to host memory (waits for the kernels).
    template <class T> void download(const Buffer<T>& b, T* data, size_t count) {
        downloadBytes(b.handle(), b.size() * sizeof(T), data, count * sizeof(T));
    }

    /// A kernel built from OpenCL C source given here rather than kernels/ (not cached): for the
    /// tests' minimal kernels that show a driver's or simulator's behaviour.
    std::shared_ptr<detail::KernelHandle> kernelFromSource(const std::string& source, const std::string& name,
                                                           const std::string& options = "");

    /// Programs built so far (for tests of the cache).
    size_t cachedPrograms() const;

  private:
    struct Impl;
    Device();
    std::shared_ptr<detail::BufferHandle> uploadBytes(const void* data, size_t bytes);
    std::shared_ptr<detail::BufferHandle> allocateBytes(size_t bytes);
    std::shared_ptr<detail::BufferHandle> wrapBytes(const void* data, size_t bytes);
    void downloadBytes(const detail::BufferHandle* buffer, size_t capacity, void* data, size_t bytes);
    bool reference_ = false;
    DeviceInfo info_;
    std::unique_ptr<Impl> impl_;
};

using DevicePtr = std::shared_ptr<Device>;

template <class... Args>
Kernel<Args...>::Kernel(Device& device, const std::string& file, const std::string& name,
                        const std::string& options)
    : handle_(device.kernel(file, name, options)) {}

} // namespace pp
