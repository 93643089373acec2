// Fuzz target: an image file as every reader of probes takes it (core/image.cpp and the
// OpenImageIO module it loads): the header bound, the NaN/Inf check, the planar copy.
#include "core/image.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return pp::fuzz::expectInputErrorOnly(
        [&] { (void)pp::readImage(pp::fuzz::asFile(data, size, "probe.exr")); });
}
