// OpenCL platform/device discovery, selection, the program cache, buffers and
// launches. The only file that includes the OpenCL headers; every cl::Error
// becomes a DeviceError in guarded() below.
#include "device/device.hpp"

#include <CL/opencl.hpp>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>

#include "core/atomic_file.hpp"
#include "core/embedded.hpp"
#include "core/errors.hpp"
#include "core/hash.hpp"

namespace pp {
namespace {

const char* kInstallHint =
    "no usable OpenCL device. Install PoCL's CPU device with `apt-get install pocl-opencl-icd "
    "ocl-icd-libopencl1` (scripts/setup does this), or run with --device reference to use the "
    "float64 C++ reference without OpenCL";

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

// Where built programs are kept between runs: PROBEPLACE_KERNEL_CACHE ("off" for nowhere),
// else $XDG_CACHE_HOME/probeplace/kernels, else ~/.cache/probeplace/kernels.
std::filesystem::path binaryCacheDir() {
    if (const char* p = std::getenv("PROBEPLACE_KERNEL_CACHE")) {
        if (std::string(p) == "off" || !*p) return {};
        return p;
    }
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
        return std::filesystem::path(x) / "probeplace" / "kernels";
    if (const char* h = std::getenv("HOME"); h && *h)
        return std::filesystem::path(h) / ".cache" / "probeplace" / "kernels";
    return {};
}

// A program from the binary the driver gave us last time; null when there is none or the
// driver refuses it (then the caller builds from source, as on a first run).
std::optional<cl::Program> programFromBinary(const cl::Context& context, const cl::Device& device,
                                             const std::filesystem::path& file, const std::string& options) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return std::nullopt;
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.empty()) return std::nullopt;
    try {
        std::vector<cl_int> status;
        cl::Program program(context, {device}, cl::Program::Binaries{bytes}, &status);
        if (status.empty() || status[0] != CL_SUCCESS) return std::nullopt;
        program.build(std::vector<cl::Device>{device}, options.c_str());
        return program;
    } catch (const cl::Error&) {
        return std::nullopt;
    }
}

// Keeps a built program's binary for the next run; a cache that cannot be written is skipped.
void keepBinary(const cl::Program& program, const std::filesystem::path& file) {
    try {
        const auto binaries = program.getInfo<CL_PROGRAM_BINARIES>();
        if (binaries.size() != 1 || binaries[0].empty()) return;
        writeFileAtomic(file, std::string(binaries[0].begin(), binaries[0].end())); // makes the folder
    } catch (const std::exception&) {
    }
}

struct Found {
    DeviceInfo info;
    cl::Device device;
};

std::vector<Found> enumerate() {
    std::vector<Found> out;
    std::vector<cl::Platform> platforms;
    try {
        cl::Platform::get(&platforms);
    } catch (const cl::Error&) {
        return out; // no ICD loader target, no platform: an empty list
    }
    for (auto& p : platforms) {
        std::vector<cl::Device> devices;
        try {
            p.getDevices(CL_DEVICE_TYPE_ALL, &devices);
        } catch (const cl::Error&) {
            continue;
        }
        for (auto& d : devices) {
            DeviceInfo i;
            i.index = int(out.size());
            i.platform = p.getInfo<CL_PLATFORM_NAME>();
            i.name = d.getInfo<CL_DEVICE_NAME>();
            i.vendor = d.getInfo<CL_DEVICE_VENDOR>();
            i.version = d.getInfo<CL_DEVICE_VERSION>();
            i.driver = d.getInfo<CL_DRIVER_VERSION>();
            auto type = d.getInfo<CL_DEVICE_TYPE>();
            i.isGpu = type & CL_DEVICE_TYPE_GPU;
            i.isCpu = type & CL_DEVICE_TYPE_CPU;
            i.computeUnits = d.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
            i.globalMemory = d.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
            i.maxWorkGroupSize = d.getInfo<CL_DEVICE_MAX_WORK_GROUP_SIZE>();
            i.localMemory = d.getInfo<CL_DEVICE_LOCAL_MEM_SIZE>();
            i.fp64 = d.getInfo<CL_DEVICE_EXTENSIONS>().find("cl_khr_fp64") != std::string::npos;
            i.hostUnifiedMemory = d.getInfo<CL_DEVICE_HOST_UNIFIED_MEMORY>();
            i.baseAddressAlignment = d.getInfo<CL_DEVICE_MEM_BASE_ADDR_ALIGN>() / 8; // given in bits
            // Trim the NUL that some drivers leave in strings.
            for (auto* s : {&i.platform, &i.name, &i.vendor, &i.version, &i.driver})
                s->erase(std::find(s->begin(), s->end(), '\0'), s->end());
            out.push_back({i, d});
        }
    }
    return out;
}

const char* errorName(cl_int code) {
    switch (code) {
    case CL_DEVICE_NOT_AVAILABLE:
        return "CL_DEVICE_NOT_AVAILABLE";
    case CL_MEM_OBJECT_ALLOCATION_FAILURE:
        return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
    case CL_OUT_OF_RESOURCES:
        return "CL_OUT_OF_RESOURCES";
    case CL_OUT_OF_HOST_MEMORY:
        return "CL_OUT_OF_HOST_MEMORY";
    case CL_BUILD_PROGRAM_FAILURE:
        return "CL_BUILD_PROGRAM_FAILURE";
    case CL_INVALID_VALUE:
        return "CL_INVALID_VALUE";
    case CL_INVALID_BUFFER_SIZE:
        return "CL_INVALID_BUFFER_SIZE";
    case CL_INVALID_KERNEL_NAME:
        return "CL_INVALID_KERNEL_NAME";
    case CL_INVALID_KERNEL_ARGS:
        return "CL_INVALID_KERNEL_ARGS";
    case CL_INVALID_ARG_INDEX:
        return "CL_INVALID_ARG_INDEX";
    case CL_INVALID_ARG_SIZE:
        return "CL_INVALID_ARG_SIZE";
    case CL_INVALID_WORK_GROUP_SIZE:
        return "CL_INVALID_WORK_GROUP_SIZE";
    case CL_INVALID_WORK_ITEM_SIZE:
        return "CL_INVALID_WORK_ITEM_SIZE";
    case CL_INVALID_GLOBAL_WORK_SIZE:
        return "CL_INVALID_GLOBAL_WORK_SIZE";
    case CL_INVALID_MEM_OBJECT:
        return "CL_INVALID_MEM_OBJECT";
    case CL_INVALID_HOST_PTR:
        return "CL_INVALID_HOST_PTR";
    case CL_INVALID_OPERATION:
        return "CL_INVALID_OPERATION";
    default:
        return "OpenCL error";
    }
}

// The one place where OpenCL failures become the device error (exit 3): the message names
// the call that failed (cl::Error's what() is the C API function), its status and what we
// were doing.
template <class F> auto guarded(const std::string& doing, F&& f) -> decltype(f()) {
    try {
        return f();
    } catch (const cl::Error& e) {
        throw DeviceError(std::string(e.what()) + " failed with " + errorName(e.err()) + " (" +
                          std::to_string(e.err()) + ") while " + doing);
    }
}

} // namespace

namespace detail {

struct BufferHandle {
    cl::Buffer buffer;
};

struct KernelHandle {
    cl::Kernel kernel;
    cl::CommandQueue queue;
    std::string label; ///< "kernels/FILE: NAME", for messages
};

void setBufferArg(KernelHandle& k, unsigned index, const BufferHandle* buffer) {
    if (!buffer)
        throw std::logic_error(k.label + ": argument " + std::to_string(index) + " is an empty buffer");
    guarded("setting argument " + std::to_string(index) + " of " + k.label,
            [&] { k.kernel.setArg(index, buffer->buffer); });
}

void setValueArg(KernelHandle& k, unsigned index, const void* value, size_t bytes) {
    guarded("setting argument " + std::to_string(index) + " of " + k.label,
            [&] { k.kernel.setArg(index, bytes, value); });
}

void enqueue(KernelHandle& k, size_t items, size_t localSize) {
    guarded("running " + k.label + " over " + std::to_string(items) + " items", [&] {
        if (localSize) {
            const size_t global = (items + localSize - 1) / localSize * localSize;
            k.queue.enqueueNDRangeKernel(k.kernel, cl::NullRange, cl::NDRange(global),
                                         cl::NDRange(localSize));
        } else {
            k.queue.enqueueNDRangeKernel(k.kernel, cl::NullRange, cl::NDRange(items), cl::NullRange);
        }
    });
}

} // namespace detail

struct Device::Impl {
    cl::Device device;
    cl::Context context;
    cl::CommandQueue queue;
    std::map<std::string, cl::Program> programs;

    cl::Program program(const std::string& file, const std::string& name, const std::string& fullOptions,
                        const DeviceInfo& info);
};

Device::Device() : impl_(std::make_unique<Impl>()) {}
Device::~Device() = default;

std::vector<DeviceInfo> listDevices() {
    std::vector<DeviceInfo> out;
    for (auto& f : enumerate())
        out.push_back(f.info);
    return out;
}

std::shared_ptr<Device> Device::open(const std::string& requested) {
    std::string selector = requested;
    if (selector.empty())
        if (const char* env = std::getenv("PROBEPLACE_DEVICE")) selector = env;
    selector = lower(selector);

    std::shared_ptr<Device> dev(new Device());
    if (selector == "reference") {
        dev->reference_ = true;
        dev->info_.name = "reference";
        return dev;
    }

    auto all = enumerate();
    if (all.empty()) throw DeviceError(kInstallHint);

    const Found* pick = nullptr;
    auto firstWhere = [&](auto pred) -> const Found* {
        for (auto& f : all)
            if (pred(f.info)) return &f;
        return nullptr;
    };
    if (selector.empty()) {
        pick = firstWhere([](const DeviceInfo& i) { return i.isGpu; });
        if (!pick) pick = &all.front();
    } else if (selector == "cpu" || selector == "gpu") {
        bool gpu = selector == "gpu";
        pick = firstWhere([&](const DeviceInfo& i) { return gpu ? i.isGpu : i.isCpu; });
        if (!pick)
            throw DeviceError("--device " + selector + ": no OpenCL " + selector + " device (" +
                              std::to_string(all.size()) + " device(s) found; see `probeplace devices`)");
    } else if (std::all_of(selector.begin(), selector.end(), ::isdigit)) {
        size_t k = std::stoul(selector);
        if (k >= all.size())
            throw DeviceError("--device " + selector + ": expected an index below " +
                              std::to_string(all.size()) + " (see `probeplace devices`)");
        pick = &all[k];
    } else {
        pick = firstWhere([&](const DeviceInfo& i) {
            return lower(i.name).find(selector) != std::string::npos ||
                   lower(i.platform).find(selector) != std::string::npos;
        });
        if (!pick)
            throw DeviceError("--device " + selector +
                              ": expected cpu, gpu, reference, an index or part of a device name; "
                              "no device matches (see `probeplace devices`)");
    }

    dev->info_ = pick->info;
    guarded("opening OpenCL device " + pick->info.name, [&] {
        dev->impl_->device = pick->device;
        dev->impl_->context = cl::Context(pick->device);
        dev->impl_->queue = cl::CommandQueue(dev->impl_->context, pick->device);
    });
    return dev;
}

std::string Device::description() const {
    if (reference_) return "reference (float64 C++ twins, no OpenCL)";
    return info_.name + " (" + info_.platform + ", " + info_.version + ")";
}

size_t Device::cachedPrograms() const {
    return impl_->programs.size();
}

namespace {

cl::Kernel namedKernel(const cl::Program& program, const std::string& file, const std::string& name) {
    try {
        return cl::Kernel(program, name.c_str());
    } catch (const cl::Error& e) {
        throw DeviceError("kernels/" + file + ": no kernel " + name + " (" + e.what() + ")");
    }
}

} // namespace

cl::Program Device::Impl::program(const std::string& file, const std::string& name,
                                  const std::string& fullOptions, const DeviceInfo& info) {
    const auto& sources = embeddedKernels();
    auto it = sources.find(file);
    if (it == sources.end()) throw std::logic_error("no embedded kernel file " + file);
    const std::string key =
        std::to_string(fnv1a(it->second)) + "|" + fullOptions + "|" + info.name + "|" + info.driver;
    auto cached = programs.find(key);
    if (cached != programs.end()) return cached->second;
    // The source goes through the driver's front end each time (PoCL: 10-20 ms of clang per
    // file even when its own cache has the code), so the binary is kept on disk, keyed by the
    // source, the options, the device and the driver.
    const std::filesystem::path dir = binaryCacheDir();
    const std::string hex = hex16(fnv1a(key + "|" + info.platform + "|" + info.version));
    const std::filesystem::path binary =
        dir.empty() ? std::filesystem::path() : dir / (file + "-" + hex + ".bin");
    if (!binary.empty())
        if (auto kept = programFromBinary(context, device, binary, fullOptions)) {
            // A binary that builds but lacks the kernel is not this source's: build it anew.
            try {
                namedKernel(*kept, file, name);
                return programs.emplace(key, *kept).first->second;
            } catch (const DeviceError&) {
                std::error_code ec;
                std::filesystem::remove(binary, ec);
            }
        }
    cl::Program built(context, it->second);
    try {
        built.build(std::vector<cl::Device>{device}, fullOptions.c_str());
    } catch (const cl::Error&) {
        std::string log;
        try {
            log = built.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device);
        } catch (const cl::Error&) {
        }
        throw DeviceError("kernels/" + file + " does not build on " + info.name + " with options \"" +
                          fullOptions + "\"; build log:\n" + log);
    }
    if (!binary.empty()) keepBinary(built, binary);
    return programs.emplace(key, built).first->second;
}

std::shared_ptr<detail::KernelHandle> Device::kernel(const std::string& file, const std::string& name,
                                                     const std::string& options) {
    if (reference_) throw std::logic_error("kernel() called on the reference device");
    const std::string fullOptions = "-cl-std=CL1.2 " + options;
    return guarded("building kernels/" + file + " with \"" + fullOptions + "\"", [&] {
        cl::Program program = impl_->program(file, name, fullOptions, info_);
        auto h = std::make_shared<detail::KernelHandle>();
        h->kernel = namedKernel(program, file, name);
        h->queue = impl_->queue;
        h->label = "kernels/" + file + ": " + name;
        return h;
    });
}

std::shared_ptr<detail::KernelHandle>
Device::kernelFromSource(const std::string& source, const std::string& name, const std::string& options) {
    if (reference_) throw std::logic_error("kernelFromSource() called on the reference device");
    const std::string fullOptions = "-cl-std=CL1.2 " + options;
    return guarded("building a kernel from source with \"" + fullOptions + "\"", [&] {
        cl::Program built(impl_->context, source);
        try {
            built.build(std::vector<cl::Device>{impl_->device}, fullOptions.c_str());
        } catch (const cl::Error&) {
            throw DeviceError("a kernel from source does not build on " + info_.name + "; build log:\n" +
                              built.getBuildInfo<CL_PROGRAM_BUILD_LOG>(impl_->device));
        }
        auto h = std::make_shared<detail::KernelHandle>();
        h->kernel = namedKernel(built, "(source)", name);
        h->queue = impl_->queue;
        h->label = "source: " + name;
        return h;
    });
}

std::shared_ptr<detail::BufferHandle> Device::uploadBytes(const void* data, size_t bytes) {
    // A zero-sized buffer is invalid in OpenCL; callers may have nothing to upload.
    return guarded("uploading " + std::to_string(bytes) + " bytes to " + info_.name, [&] {
        auto h = std::make_shared<detail::BufferHandle>();
        h->buffer = cl::Buffer(impl_->context, CL_MEM_READ_ONLY, std::max<size_t>(bytes, 4));
        if (bytes) impl_->queue.enqueueWriteBuffer(h->buffer, CL_TRUE, 0, bytes, data);
        return h;
    });
}

std::shared_ptr<detail::BufferHandle> Device::wrapBytes(const void* data, size_t bytes) {
    if (bytes == 0) return allocateBytes(4);
    // CL_MEM_USE_HOST_PTR lets a driver keep its own copy and decide when to fill it, and a GPU
    // driver copies anyway (often through a staging buffer when the pointer is not aligned to its
    // liking), as does Intel's CPU runtime where the pointer is not aligned to
    // CL_DEVICE_MEM_BASE_ADDR_ALIGN: there, an explicit copy now is the same work with no driver
    // rule to rely on.
    const size_t align = std::max<size_t>(info_.baseAddressAlignment, 1);
    if (!info_.hostUnifiedMemory || reinterpret_cast<uintptr_t>(data) % align != 0)
        return uploadBytes(data, bytes);
    return guarded("wrapping " + std::to_string(bytes) + " bytes of host memory for " + info_.name, [&] {
        auto h = std::make_shared<detail::BufferHandle>();
        h->buffer = cl::Buffer(impl_->context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, bytes,
                               const_cast<void*>(data));
        return h;
    });
}

std::shared_ptr<detail::BufferHandle> Device::allocateBytes(size_t bytes) {
    return guarded("allocating " + std::to_string(bytes) + " bytes on " + info_.name, [&] {
        auto h = std::make_shared<detail::BufferHandle>();
        h->buffer = cl::Buffer(impl_->context, CL_MEM_READ_WRITE, std::max<size_t>(bytes, 4));
        return h;
    });
}

void Device::downloadBytes(const detail::BufferHandle* buffer, size_t capacity, void* data, size_t bytes) {
    if (!bytes) return;
    if (!buffer || bytes > capacity)
        throw std::logic_error("download of " + std::to_string(bytes) + " bytes from a buffer of " +
                               std::to_string(capacity));
    guarded("downloading " + std::to_string(bytes) + " bytes from " + info_.name,
            [&] { impl_->queue.enqueueReadBuffer(buffer->buffer, CL_TRUE, 0, bytes, data); });
}

} // namespace pp
