// The one device fixture: the device under test comes from
// PROBEPLACE_DEVICE (cpu, gpu, reference, an index or a name), default "cpu".
#pragma once
#include <cstdint>
#include <cstdlib>
#include <random>
#include <string>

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

} // namespace pp::test
