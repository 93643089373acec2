#include "place/engine_probes.hpp"

#include <nlohmann/json.hpp>

#include "core/bounds.hpp"
#include "core/errors.hpp"
#include "core/image.hpp"
#include "core/json_file.hpp"

namespace pp {

std::filesystem::path probeFile(const std::filesystem::path& dir, uint32_t g) {
    return dir / (std::to_string(g) + ".exr");
}

Grid loadProbeGrid(const std::filesystem::path& dir) {
    const std::filesystem::path file = dir / "grid.json";
    const nlohmann::json j =
        readJsonFile(file, "the grid of a --probes-dir folder (min, spacing, dims, valid)");
    const std::string at = file.string() + ": ";
    auto numbers = [&](const char* field, int n) {
        if (!j.contains(field) || !j[field].is_array() || int(j[field].size()) != n)
            throw InputError(at + field + ": expected an array of " + std::to_string(n) + " numbers");
        for (const auto& v : j[field])
            if (!v.is_number())
                throw InputError(at + field + ": expected an array of " + std::to_string(n) + " numbers");
        return j[field];
    };
    Grid g;
    const auto mn = numbers("min", 3), dims = numbers("dims", 3);
    for (int c = 0; c < 3; ++c) {
        if (!coordinateOk(mn[c].get<double>()))
            throw InputError(at + "min: " + coordinateExpectation() + ", got " + mn.dump());
        g.min[c] = mn[c].get<float>();
        // Compared as JSON values: get<long>() of 2^64 - 1 or 4294967297 would wrap.
        if (!dims[c].is_number_integer() || dims[c] < 1 || dims[c] > 100000)
            throw InputError(at + "dims: expected three integers in [1, 100000], got " + dims.dump());
        g.dims[c] = dims[c].get<int>();
    }
    if (!j.contains("spacing") || !j["spacing"].is_number() || !(j["spacing"].get<double>() >= kMinSpacing) ||
        !(j["spacing"].get<double>() <= 2 * kMaxCoordinate))
        throw InputError(at + "spacing: expected a number of metres in [1e-04, 2e+06]");
    g.spacing = j["spacing"].get<float>();
    if (g.size() > 50'000'000) throw InputError(at + "dims: expected at most 50 million grid points");
    const glm::vec3 far = g.min + g.spacing * glm::vec3(g.dims - 1);
    if (!coordinateOk(far))
        throw InputError(at +
                         "dims: the grid's last point lies beyond the bound: " + coordinateExpectation());
    g.state.assign(g.size(), PointState::Valid);
    if (j.contains("valid")) {
        const auto& v = j["valid"];
        if (!v.is_array() || v.size() != g.size())
            throw InputError(at + "valid: expected an array of " + std::to_string(g.size()) +
                             " flags (0 or 1, x fastest)");
        for (size_t k = 0; k < g.size(); ++k) {
            if (!v[k].is_number_integer() || (v[k] != 0 && v[k] != 1))
                throw InputError(at + "valid[" + std::to_string(k) + "]: expected 0 or 1, got " +
                                 v[k].dump());
            if (v[k] == 0) g.state[k] = PointState::InsideGeometry;
        }
    }
    for (const auto& [k, _] : j.items())
        if (k != "min" && k != "spacing" && k != "dims" && k != "valid")
            throw InputError(at + k + ": unknown field; expected min, spacing, dims, valid");
    return g;
}

void probeSize(const std::filesystem::path& dir, uint32_t g, int& w, int& h) {
    const PlanarImage img = readImage(probeFile(dir, g));
    w = img.width;
    h = img.height;
}

void readProbes(const std::filesystem::path& dir, const uint32_t* g, size_t n, int w, int h, float* out) {
    const size_t stride = size_t(3) * w * h;
    for (size_t k = 0; k < n; ++k) {
        const std::filesystem::path file = probeFile(dir, g[k]);
        const PlanarImage img = readImage(file);
        if (img.width != w || img.height != h)
            throw InputError(file.string() + ": expected " + std::to_string(w) + "x" + std::to_string(h) +
                             " like the other probes, got " + std::to_string(img.width) + "x" +
                             std::to_string(img.height));
        std::copy(img.pixels.begin(), img.pixels.end(), out + k * stride);
    }
}

} // namespace pp
