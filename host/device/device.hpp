// The one object that talks to OpenCL: platform, device,
// context, queue and a cache of built programs keyed by source hash, build
// options and device. Stages ask it for kernels and buffers. A Device opened
// as "reference" has no OpenCL at all: stages then run their float64 twins.
#pragma once
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <CL/opencl.hpp>

namespace pp {

/// One OpenCL device as `probeplace devices` lists it.
struct DeviceInfo {
    int index = 0;        ///< position in the flattened list over all platforms
    std::string platform; ///< platform name
    std::string name, vendor, version, driver;
    bool isGpu = false, isCpu = false;
    unsigned computeUnits = 0;
    unsigned long long globalMemory = 0;
    bool fp64 = false;
};

/// Every platform and device; an empty list when there is no ICD or no device.
std::vector<DeviceInfo> listDevices();

class Device {
  public:
    /// Opens the device a selector names: "cpu", "gpu", an index, a name substring
    /// (case-insensitive, device or platform name) or "reference". Empty: PROBEPLACE_DEVICE,
    /// else the first GPU, else the first device. Throws DeviceError when none fits.
    static std::shared_ptr<Device> open(const std::string& selector = "");

    bool isReference() const { return reference_; }
    /// "reference (float64 C++)" or "NAME (PLATFORM, VERSION)".
    std::string description() const;
    const DeviceInfo& info() const { return info_; }

    /// A kernel from kernels/<file>, built with options (and -cl-std=CL1.2) once per
    /// (source hash, options, device). A build failure throws DeviceError with the file,
    /// the options and the build log. Built programs are also kept on disk as the driver's
    /// binaries (PROBEPLACE_KERNEL_CACHE, else ~/.cache/probeplace/kernels; "off" for none),
    /// so that the next run skips the driver's front end.
    cl::Kernel kernel(const std::string& file, const std::string& name, const std::string& options = "");

    cl::Context& context() { return context_; }
    cl::CommandQueue& queue() { return queue_; }

    /// A device buffer holding a copy of host data (read-only for kernels), or uninitialised.
    cl::Buffer upload(const void* data, size_t bytes);
    cl::Buffer allocate(size_t bytes);
    /// A read-only buffer over host memory that must outlive the kernels using it: a CPU
    /// device reads it in place, a GPU driver copies it.
    cl::Buffer wrap(const void* data, size_t bytes);
    void download(const cl::Buffer& buffer, void* data, size_t bytes);

    /// Runs a 1-D kernel over n items (rounded up to the local size when one is given).
    void run(cl::Kernel& kernel, size_t n, size_t localSize = 0);

    /// Programs built so far (for tests of the cache).
    size_t cachedPrograms() const { return programs_.size(); }

  private:
    Device() = default;
    static cl::Kernel namedKernel(const cl::Program& program, const std::string& file,
                                  const std::string& name);
    bool reference_ = false;
    DeviceInfo info_;
    cl::Device device_;
    cl::Context context_;
    cl::CommandQueue queue_;
    std::map<std::string, cl::Program> programs_;
};

using DevicePtr = std::shared_ptr<Device>;

} // namespace pp
