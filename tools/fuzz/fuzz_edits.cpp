// Fuzz target: an artist's edits file (place/edits.cpp).
#include "fuzz_input.hpp"
#include "place/edits.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return pp::fuzz::expectInputErrorOnly(
        [&] { (void)pp::loadEdits(pp::fuzz::asFile(data, size, "edits.json")); });
}
