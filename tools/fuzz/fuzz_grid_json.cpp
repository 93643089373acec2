// Fuzz target: the grid.json of a --probes-dir folder (place/engine_probes.cpp).
#include "fuzz_input.hpp"
#include "place/engine_probes.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    return pp::fuzz::expectInputErrorOnly([&] {
        const auto file = pp::fuzz::asFile(data, size, "probes/grid.json");
        (void)pp::loadProbeGrid(file.parent_path());
    });
}
