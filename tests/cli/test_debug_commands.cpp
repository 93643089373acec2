// The commands for people debugging a placement: devices, features, distance,
// and the exit codes of docs/design.md#command-line-and-exit-codes.
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "../fixture.hpp"
#include "cli_run.hpp"
#include "core/image.hpp"

using namespace pp;
namespace fs = std::filesystem;

namespace {

fs::path tempDir() {
    fs::path d = fs::temp_directory_path() / ("probeplace-cli-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
}

// A probe with a bright patch at the top and a warm dim rest, scaled by s.
fs::path writeProbe(const fs::path& dir, const std::string& name, float s) {
    PlanarImage img{64, 32, std::vector<float>(3 * 64 * 32)};
    for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 64; ++i) {
            const bool lamp = j < 4 && i > 20 && i < 30;
            const float c[3] = {lamp ? 20.0f : 0.4f, lamp ? 20.0f : 0.3f, lamp ? 20.0f : 0.2f};
            for (int k = 0; k < 3; ++k)
                img.plane(k)[j * 64 + i] = s * c[k];
        }
    const fs::path p = dir / name;
    writeProbeExr(p, img);
    return p;
}

} // namespace

TEST_CASE("features --json prints the features of docs/design.md#features", "[cli]") {
    const fs::path dir = tempDir();
    const fs::path a = writeProbe(dir, "a.exr", 1.0f);
    const test::CliResult r =
        test::runCli("features '" + a.string() + "' --json --device " + test::deviceSelector());
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.output);
    REQUIRE(j["light_vector"].size() == 3);
    CHECK(j["light_vector"][1].get<double>() > 0); // the lamp is at the top: f points up
    CHECK(j["luminance_histogram"]["bins"] == 64);
    CHECK(j["luminance_histogram"]["min_log2"] == -24);
    CHECK(j["luminance_histogram"]["max_log2"] == 24);
    CHECK(j["luminance_histogram"]["values"].size() == 64);
    CHECK(j["hue_histogram"]["bins"] == 36);
    CHECK(j["fft"]["order"] == 6);
    REQUIRE(j["fft"]["coefficients"].size() == 43);
    CHECK(j["fft"]["coefficients"][0]["kx"] == 0);
    CHECK(j["fft"]["coefficients"][0]["ky"] == 0);
    CHECK(j["fft"]["coefficients"][0]["magnitude"].get<double>() == Approx(1.0).epsilon(1e-5));
    fs::remove_all(dir);
}

TEST_CASE("distance --json: a probe 8x brighter is 3 stops away and still matches in structure", "[cli]") {
    const fs::path dir = tempDir();
    const fs::path a = writeProbe(dir, "a.exr", 1.0f), b = writeProbe(dir, "b.exr", 8.0f);
    const std::string dev = " --device " + test::deviceSelector();
    test::CliResult r = test::runCli("distance '" + a.string() + "' '" + a.string() + "' --json" + dev);
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    auto j = nlohmann::json::parse(r.output);
    CHECK(j["emd_luminance"].get<double>() == Approx(0).margin(1e-6));
    CHECK(j["match"] == true);
    CHECK(j["settings"]["fft_weight_base"].get<double>() == Approx(0.8));
    r = test::runCli("distance '" + a.string() + "' '" + b.string() + "' --json" + dev);
    REQUIRE(r.exitCode == 0);
    j = nlohmann::json::parse(r.output);
    CHECK(j["emd_luminance"].get<double>() == Approx(3.0).margin(0.01));
    CHECK(j["emd_hue"].get<double>() == Approx(0).margin(1e-3));
    CHECK(j["fft_distance"].get<double>() == Approx(0).margin(1e-6));
    CHECK(j["normalized"].get<double>() == Approx(j["emd_luminance"].get<double>() / 3.0).epsilon(1e-4));
    fs::remove_all(dir);
}

TEST_CASE("a missing or corrupt image exits 2 naming the file", "[cli]") {
    const fs::path dir = tempDir();
    test::CliResult r = test::runCli("features '" + (dir / "nope.exr").string() + "'");
    CHECK(r.exitCode == 2);
    CHECK(r.output.find("nope.exr") != std::string::npos);
    std::ofstream(dir / "bad.exr") << "this is not an EXR file";
    r = test::runCli("distance '" + (dir / "bad.exr").string() + "' '" + (dir / "bad.exr").string() + "'");
    CHECK(r.exitCode == 2);
    CHECK(r.output.find("bad.exr") != std::string::npos);
    fs::remove_all(dir);
}

TEST_CASE("a missing image I/O module is named, and programs that read no image never load it", "[cli]") {
    const fs::path dir = tempDir();
    const fs::path a = writeProbe(dir, "a.exr", 1.0f);
    const std::string missing = "PROBEPLACE_IMAGEIO_MODULE='" + (dir / "libnone.so").string() + "'";
    const test::CliResult r = test::runCli("features '" + a.string() + "' --device reference", missing);
    CHECK(r.exitCode == 1);
    CHECK(r.output.find("libnone.so") != std::string::npos);
    CHECK(r.output.find("image I/O module") != std::string::npos);
    // Listing devices reads no image, so OpenImageIO (and its ~260 libraries) is not loaded.
    CHECK(test::runCli("devices", missing).exitCode == 0);
    fs::remove_all(dir);
}

TEST_CASE("no usable OpenCL device exits 3 and says how to install PoCL", "[cli]") {
    const fs::path dir = tempDir();
    const fs::path a = writeProbe(dir, "a.exr", 1.0f);
    // An empty vendor folder: the ICD loader finds no platform at all.
    fs::create_directories(dir / "icd");
    const test::CliResult r = test::runCli("features '" + a.string() + "' --device cpu",
                                           "OCL_ICD_VENDORS='" + (dir / "icd").string() + "'");
    INFO(r.output);
    CHECK(r.exitCode == 3);
    CHECK(r.output.find("pocl-opencl-icd") != std::string::npos);
    // The reference needs no OpenCL.
    CHECK(test::runCli("features '" + a.string() + "' --device reference",
                       "OCL_ICD_VENDORS='" + (dir / "icd").string() + "'")
              .exitCode == 0);
    fs::remove_all(dir);
}

TEST_CASE("devices lists the OpenCL devices and the reference", "[cli]") {
    test::CliResult r = test::runCli("devices");
    REQUIRE(r.exitCode == 0);
    CHECK(r.output.find("reference") != std::string::npos);
    r = test::runCli("devices --json");
    REQUIRE(r.exitCode == 0);
    const auto j = nlohmann::json::parse(r.output);
    REQUIRE(j.is_array());
    for (const auto& d : j) {
        CHECK(d.contains("name"));
        CHECK(d.contains("compute_units"));
        CHECK(d.contains("fp64"));
    }
}

TEST_CASE("place: a bad scene exits 2 naming the file and the field, and writes nothing", "[cli]") {
    const fs::path dir = tempDir();
    std::ofstream(dir / "bad.json")
        << R"({"name": "x", "grid": {"min": [0,0,0], "max": [1,1,1], "spacing": "big"}})";
    const test::CliResult r =
        test::runCli("place '" + (dir / "bad.json").string() + "' -o '" + (dir / "out").string() + "'");
    INFO(r.output);
    CHECK(r.exitCode == 2);
    CHECK(r.output.find("bad.json") != std::string::npos);
    CHECK(r.output.find("spacing") != std::string::npos);
    CHECK(!fs::exists(dir / "out"));
    fs::remove_all(dir);
}
