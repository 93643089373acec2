// The device layer: selection, the program cache, and build failures.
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
