// The device layer: selection, the program cache, and build failures.
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "../fixture.hpp"
#include "core/errors.hpp"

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
