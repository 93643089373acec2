// OpenCL platform/device discovery, selection and the program cache.
#include "device/device.hpp"

#include <algorithm>
#include <cctype>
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
            i.fp64 = d.getInfo<CL_DEVICE_EXTENSIONS>().find("cl_khr_fp64") != std::string::npos;
            // Trim the NUL that some drivers leave in strings.
            for (auto* s : {&i.platform, &i.name, &i.vendor, &i.version, &i.driver})
                s->erase(std::find(s->begin(), s->end(), '\0'), s->end());
            out.push_back({i, d});
        }
    }
    return out;
}

} // namespace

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
    dev->device_ = pick->device;
    try {
        dev->context_ = cl::Context(dev->device_);
        dev->queue_ = cl::CommandQueue(dev->context_, dev->device_);
    } catch (const cl::Error& e) {
        throw DeviceError(std::string("cannot open OpenCL device ") + pick->info.name + ": " + e.what() +
                          " (error " + std::to_string(e.err()) + ")");
    }
    return dev;
}

std::string Device::description() const {
    if (reference_) return "reference (float64 C++ twins, no OpenCL)";
    return info_.name + " (" + info_.platform + ", " + info_.version + ")";
}

cl::Kernel Device::kernel(const std::string& file, const std::string& name, const std::string& options) {
    if (reference_) throw std::logic_error("kernel() called on the reference device");
    const auto& sources = embeddedKernels();
    auto it = sources.find(file);
    if (it == sources.end()) throw std::logic_error("no embedded kernel file " + file);
    const std::string fullOptions = "-cl-std=CL1.2 " + options;
    const std::string key =
        std::to_string(fnv1a(it->second)) + "|" + fullOptions + "|" + info_.name + "|" + info_.driver;
    auto cached = programs_.find(key);
    if (cached != programs_.end()) return namedKernel(cached->second, file, name);
    // The source goes through the driver's front end each time (PoCL: 10-20 ms of clang per
    // file even when its own cache has the code), so the binary is kept on disk, keyed by the
    // source, the options, the device and the driver.
    const std::filesystem::path dir = binaryCacheDir();
    const std::string hex = hex16(fnv1a(key + "|" + info_.platform + "|" + info_.version));
    const std::filesystem::path binary =
        dir.empty() ? std::filesystem::path() : dir / (file + "-" + hex + ".bin");
    if (!binary.empty())
        if (auto program = programFromBinary(context_, device_, binary, fullOptions)) {
            try {
                cl::Kernel k = namedKernel(*program, file, name);
                programs_.emplace(key, *program);
                return k;
            } catch (const DeviceError&) {
                // A binary that builds but lacks the kernel is not this source's: build it anew.
                std::error_code ec;
                std::filesystem::remove(binary, ec);
            }
        }
    {
        cl::Program program(context_, it->second);
        try {
            program.build(std::vector<cl::Device>{device_}, fullOptions.c_str());
        } catch (const cl::Error&) {
            std::string log;
            try {
                log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
            } catch (const cl::Error&) {
            }
            throw DeviceError("kernels/" + file + " does not build on " + info_.name + " with options \"" +
                              fullOptions + "\"; build log:\n" + log);
        }
        if (!binary.empty()) keepBinary(program, binary);
        return namedKernel(programs_.emplace(key, program).first->second, file, name);
    }
}

cl::Kernel Device::namedKernel(const cl::Program& program, const std::string& file, const std::string& name) {
    try {
        return cl::Kernel(program, name.c_str());
    } catch (const cl::Error& e) {
        throw DeviceError("kernels/" + file + ": no kernel " + name + " (" + e.what() + ")");
    }
}

cl::Buffer Device::upload(const void* data, size_t bytes) {
    // A zero-sized buffer is invalid in OpenCL; callers may have nothing to upload.
    size_t n = std::max<size_t>(bytes, 4);
    cl::Buffer b(context_, CL_MEM_READ_ONLY, n);
    if (bytes) queue_.enqueueWriteBuffer(b, CL_TRUE, 0, bytes, data);
    return b;
}

cl::Buffer Device::wrap(const void* data, size_t bytes) {
    if (bytes == 0) return allocate(4);
    return cl::Buffer(context_, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, bytes, const_cast<void*>(data));
}

cl::Buffer Device::allocate(size_t bytes) {
    return cl::Buffer(context_, CL_MEM_READ_WRITE, std::max<size_t>(bytes, 4));
}

void Device::download(const cl::Buffer& buffer, void* data, size_t bytes) {
    if (bytes) queue_.enqueueReadBuffer(buffer, CL_TRUE, 0, bytes, data);
}

void Device::run(cl::Kernel& kernel, size_t n, size_t localSize) {
    if (n == 0) return;
    if (localSize) {
        size_t global = (n + localSize - 1) / localSize * localSize;
        queue_.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(global), cl::NDRange(localSize));
    } else {
        queue_.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(n), cl::NullRange);
    }
}

} // namespace pp
