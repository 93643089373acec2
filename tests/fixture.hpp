// The one device fixture: the device under test comes from
// PROBEPLACE_DEVICE (cpu, gpu, reference, an index or a name), default "cpu".
#pragma once
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "device/device.hpp"

namespace pp::test {

inline std::string deviceSelector() {
    const char* env = std::getenv("PROBEPLACE_DEVICE");
    return env && *env ? env : "cpu";
}

/// The device under test, opened once per process.
inline DevicePtr devicePtr() {
    static DevicePtr dev = Device::open(deviceSelector());
    return dev;
}
inline Device& device() {
    return *devicePtr();
}

/// Kernel-against-twin cases compare an OpenCL device with the float64 twin; on the
/// reference device the two are one and the same code, so such a case says so and stops.
#define PP_REQUIRE_OPENCL()                                                                                  \
    do {                                                                                                     \
        if (::pp::test::device().isReference()) {                                                            \
            WARN("skipped: kernel-versus-twin needs an OpenCL device, PROBEPLACE_DEVICE=reference");         \
            return;                                                                                          \
        }                                                                                                    \
    } while (0)

/// Fresh random inputs each run, but reproducible: the seed is printed with every failure.
inline uint64_t freshSeed() {
    static const uint64_t seed = std::random_device{}() ^ (uint64_t(std::random_device{}()) << 32);
    return seed;
}

/// A fresh folder under the system temp folder (prefix, pid, a counter), removed at the end of
/// the test.
struct TempDir {
    std::filesystem::path path;
    explicit TempDir(const std::string& prefix = "pp_test_") {
        static std::atomic<int> counter{0};
        path = std::filesystem::temp_directory_path() /
               (prefix + std::to_string(::getpid()) + "_" + std::to_string(counter++));
        std::filesystem::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    /// Writes text to path/name and returns that path.
    std::filesystem::path write(const std::string& name, const std::string& text) const {
        std::ofstream(path / name, std::ios::binary) << text;
        return path / name;
    }
};

} // namespace pp::test
