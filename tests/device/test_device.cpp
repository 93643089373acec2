// The device layer: selection, the program cache, and build failures.
#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <unistd.h>

#include "../fixture.hpp"
#include "core/errors.hpp"
#include "core/page_aligned.hpp"
#include "probeplace/shared_types.h"

using namespace pp;

TEST_CASE("reference needs no OpenCL", "[device]") {
    auto dev = Device::open("reference");
    CHECK(dev->isReference());
    CHECK(dev->description().find("reference") != std::string::npos);
}

TEST_CASE("bad selectors are device errors that say what was expected", "[device]") {
    REQUIRE_THROWS_AS(Device::open("no-such-device-name"), DeviceError);
    REQUIRE_THROWS_WITH(Device::open("9999"), Catch::Contains("expected an index below"));
}

TEST_CASE("a page boundary is aligned as every OpenCL device wants to read host memory in place",
          "[device]") {
    // PixelBuffer (core/page_aligned.hpp) relies on it for the probe images.
    for (const DeviceInfo& d : listDevices()) {
        INFO(d.name << " [" << d.platform << "]: CL_DEVICE_MEM_BASE_ADDR_ALIGN " << d.baseAddressAlignment
                    << " bytes");
        CHECK(d.baseAddressAlignment > 0);
        CHECK(kPageAlignment % d.baseAddressAlignment == 0);
    }
    PixelBuffer pixels(3);
    CHECK(reinterpret_cast<uintptr_t>(pixels.data()) % kPageAlignment == 0);
}

TEST_CASE("programs are built once per source, options and device", "[device]") {
    PP_REQUIRE_OPENCL();
    auto dev = Device::open(test::deviceSelector());
    dev->kernel("emd.cl", "emd_linear", "-DBINS=64");
    CHECK(dev->cachedPrograms() == 1);
    dev->kernel("emd.cl", "emd_circular", "-DBINS=64");
    CHECK(dev->cachedPrograms() == 1);
    dev->kernel("emd.cl", "emd_linear", "-DBINS=36");
    CHECK(dev->cachedPrograms() == 2);
}

TEST_CASE("built programs are kept on disk, and a bad kept binary is built again from source", "[device]") {
    PP_REQUIRE_OPENCL();
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("probeplace-kernels-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    ::setenv("PROBEPLACE_KERNEL_CACHE", dir.c_str(), 1);
    auto kept = [&] {
        std::vector<fs::path> files;
        if (fs::is_directory(dir))
            for (const auto& e : fs::directory_iterator(dir))
                files.push_back(e.path());
        return files;
    };
    Device::open(test::deviceSelector())->kernel("emd.cl", "emd_linear", "-DBINS=64");
    const std::vector<fs::path> files = kept();
    REQUIRE(files.size() == 1);
    CHECK(files[0].filename().string().rfind("emd.cl-", 0) == 0);
    const auto size = fs::file_size(files[0]);
    CHECK(size > 0);
    // A new process (here: a new device) loads it; a binary the driver refuses is rebuilt.
    Device::open(test::deviceSelector())->kernel("emd.cl", "emd_linear", "-DBINS=64");
    CHECK(kept() == files);
    std::ofstream(files[0], std::ios::binary | std::ios::trunc) << "not a program binary";
    CHECK_NOTHROW(Device::open(test::deviceSelector())->kernel("emd.cl", "emd_linear", "-DBINS=64"));
    CHECK(fs::file_size(files[0]) == size);
    // "off" keeps nothing.
    fs::remove_all(dir);
    ::setenv("PROBEPLACE_KERNEL_CACHE", "off", 1);
    Device::open(test::deviceSelector())->kernel("emd.cl", "emd_linear", "-DBINS=64");
    CHECK(kept().empty());
    ::unsetenv("PROBEPLACE_KERNEL_CACHE");
}

TEST_CASE("a kernel that does not build names the file, the options and the log", "[device]") {
    PP_REQUIRE_OPENCL();
    auto dev = Device::open(test::deviceSelector());
    try {
        dev->kernel("emd.cl", "emd_linear", "-DBINS=");
        FAIL("expected a DeviceError");
    } catch (const DeviceError& e) {
        const std::string m = e.what();
        CHECK(m.find("kernels/emd.cl") != std::string::npos);
        CHECK(m.find("-DBINS=") != std::string::npos);
        CHECK(m.find("build log") != std::string::npos);
    }
}

TEST_CASE("a typed kernel runs with its declared arguments", "[device]") {
    PP_REQUIRE_OPENCL();
    auto dev = Device::open(test::deviceSelector());
    // Two 4-bin histograms one bin apart: the linear EMD is one bin width.
    const std::vector<float> hist{1, 0, 0, 0, 0, 1, 0, 0};
    const std::vector<std::array<uint32_t, 2>> pairs{{0, 1}, {1, 1}};
    const auto histBuf = dev->upload(hist);
    const auto pairBuf = dev->upload(pairs);
    const auto out = dev->allocate<float>(pairs.size());
    Kernel<Buffer<float>, Buffer<std::array<uint32_t, 2>>, pp_uint, float, Buffer<float>> k(
        *dev, "emd.cl", "emd_linear", "-DBINS=4");
    k.run({pairs.size()}, histBuf, pairBuf, pp_uint(pairs.size()), 0.5f, out);
    std::vector<float> d(2);
    dev->download(out, d.data(), d.size());
    CHECK(d[0] == Approx(0.5f));
    CHECK(d[1] == 0.0f);
    // Asking for more than the buffer holds is a host bug, not a device error.
    std::vector<float> tooMany(3);
    CHECK_THROWS_AS(dev->download(out, tooMany.data(), tooMany.size()), std::logic_error);
}

TEST_CASE("OpenCL failures at run time are device errors naming the call", "[device]") {
    PP_REQUIRE_OPENCL();
    auto dev = Device::open(test::deviceSelector());
    // Far beyond any device's largest allocation: clCreateBuffer refuses it.
    REQUIRE_THROWS_AS(dev->allocate<float>(size_t(1) << 42), DeviceError);
    REQUIRE_THROWS_WITH(dev->allocate<float>(size_t(1) << 42), Catch::Contains("clCreateBuffer"));
    // A work-group larger than the device allows: clEnqueueNDRangeKernel refuses it.
    const auto hist = dev->allocate<float>(8);
    const auto pairs = dev->allocate<std::array<uint32_t, 2>>(1);
    const auto out = dev->allocate<float>(1);
    Kernel<Buffer<float>, Buffer<std::array<uint32_t, 2>>, pp_uint, float, Buffer<float>> k(
        *dev, "emd.cl", "emd_linear", "-DBINS=4");
    const size_t tooWide = dev->info().maxWorkGroupSize * 2;
    try {
        k.run({tooWide, tooWide}, hist, pairs, pp_uint(1), 1.0f, out);
        FAIL("expected a DeviceError");
    } catch (const DeviceError& e) {
        const std::string m = e.what();
        CHECK(m.find("clEnqueueNDRangeKernel") != std::string::npos);
        CHECK(m.find("kernels/emd.cl: emd_linear") != std::string::npos);
    }
}

TEST_CASE("no OpenCL type is used outside host/device/", "[device]") {
    namespace fs = std::filesystem;
    const fs::path host = fs::path(PROBEPLACE_SOURCE_DIR) / "host";
    std::vector<std::string> offenders;
    for (const auto& e : fs::recursive_directory_iterator(host)) {
        if (!e.is_regular_file() || e.path().parent_path() == host / "device") continue;
        std::ifstream in(e.path());
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        for (const char* word : {"cl::", "CL/opencl", "CL/cl.h", "cl_uint", "cl_int"})
            if (text.find(word) != std::string::npos)
                offenders.push_back(e.path().string() + " uses " + word);
    }
    INFO(offenders.size() << " offender(s), first: " << (offenders.empty() ? "" : offenders[0]));
    CHECK(offenders.empty());
}
