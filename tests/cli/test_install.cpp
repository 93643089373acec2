// `cmake --install build --prefix P` gives a P/bin/probeplace that needs nothing of the source
// or build tree: run from another folder, it places probes in the embedded station and in every
// P/share/probeplace/scenes/*.json, and loads its image module to write the bake.
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using pp::test::runCommand;

TEST_CASE("an installed probeplace runs place from any folder on the station and the shipped scenes",
          "[cli][install]") {
    const fs::path root = fs::temp_directory_path() / ("pp_install_" + std::to_string(::getpid()));
    fs::remove_all(root);
    const fs::path prefix = root / "prefix", elsewhere = root / "elsewhere";
    fs::create_directories(elsewhere);
    const pp::test::CliResult install =
        runCommand("cmake --install '" PROBEPLACE_BUILD_DIR "' --prefix '" + prefix.string() + "'");
    INFO(install.output);
    REQUIRE(install.exitCode == 0);
    const fs::path exe = prefix / "bin" / "probeplace";
    REQUIRE(fs::exists(exe));
    REQUIRE(fs::exists(prefix / "lib" / "probeplace" / "libprobeplace_imageio.so"));

    // Small settings: this checks that the files are found, not the placement. The environment
    // names no module or data folder, and the working folder holds nothing of ours.
    const std::string small = " --resolution 8x4 --spp 1 --no-refine --no-lloyd --no-cache";
    auto place = [&](const std::string& scene, const std::string& out, const std::string& extra) {
        return runCommand("cd '" + elsewhere.string() +
                          "' && env -u PROBEPLACE_IMAGEIO_MODULE -u PROBEPLACE_DATA_DIR -u PROBEPLACE_OIDN "
                          "PROBEPLACE_KERNEL_CACHE=off '" +
                          exe.string() + "' place " + scene + small + extra + " -o " + out);
    };
    {
        const pp::test::CliResult r = place("", "station", " --spacing 1.5 --bake-resolution 8x4");
        INFO(r.output);
        REQUIRE(r.exitCode == 0);
        const auto j = nlohmann::json::parse(pp::test::readText(elsewhere / "station" / "probes.json"));
        CHECK(j["scene"]["name"] == "station");
        CHECK(j["probes"].size() >= 1);
        CHECK(fs::exists(elsewhere / "station" / "probes" / "000.exr")); // the image module was found
        // The denoiser that scripts/setup put in the build tree is installed beside the module.
        if (fs::exists(fs::path(PROBEPLACE_BUILD_DIR) / "oidn" / "pyoidn" / "oidn" / "lib" /
                       "libOpenImageDenoise.so.2"))
            CHECK(r.output.find("denoiser: Open Image Denoise 2.5.1 (" +
                                (prefix / "lib" / "probeplace" / "oidn" / "lib").string()) !=
                  std::string::npos);
    }
    size_t placed = 0;
    for (const auto& entry : fs::directory_iterator(prefix / "share" / "probeplace" / "scenes")) {
        const std::string text = pp::test::readText(entry.path());
        const pp::test::CliResult r =
            place("'" + entry.path().string() + "'", entry.path().stem().string(), " --bake-resolution 0x0");
        INFO(entry.path().string() << ": " << r.output);
        if (text.find("\"mesh\"") != std::string::npos) {
            // A wrapper of a real level names its meshes in ../../shared/scenes beside the sources,
            // which an install does not hold: refused, naming the mesh file.
            CHECK(r.exitCode == 2);
            CHECK(r.output.find("shared/scenes") != std::string::npos);
            continue;
        }
        CHECK(r.exitCode == 0);
        placed += r.exitCode == 0;
    }
    CHECK(placed >= 8); // the analytic scenes and the station, at least
    fs::remove_all(root);
}
