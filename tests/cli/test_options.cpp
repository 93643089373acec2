// The shared option groups: every subcommand refuses an out-of-range value with exit 2, naming
// the option, the value and the range of core/ranges.hpp, before it reads a file or renders.
#include <filesystem>
#include <fstream>
#include <limits>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "cli/options.hpp"
#include "cli_run.hpp"
#include "core/ranges.hpp"

using pp::test::runCli;

namespace {

const std::string scene = "'" PROBEPLACE_SOURCE_DIR "/scenes/two_rooms.json'";

} // namespace

TEST_CASE("place refuses every out-of-range option, naming it and the range", "[cli]") {
    const std::pair<const char*, const char*> bad[] = {
        {"--bounces 1000000", "--bounces 1000000: expected an integer in [0, 64]"},
        {"--seed -1", "--seed -1: expected a non-negative integer"},
        {"--max-probes 0", "--max-probes 0: expected an integer >= 1"},
        {"--aggressiveness nan", "--aggressiveness nan: expected a number > 0"},
        {"--aggressiveness -1", "--aggressiveness -1: expected a number > 0"},
        {"--step 0", "--step 0: expected a number in (0, 64]"},
        {"--merge-radius -1", "--merge-radius -1: expected a number >= 0"},
        {"--tau-lum 0", "--tau-lum 0: expected a number > 0"},
        {"--tau-hue -5", "--tau-hue -5: expected a number > 0"},
        {"--fft-weight-base 2", "--fft-weight-base 2: expected a number in (0, 1]"},
        {"--refine-threshold nan", "--refine-threshold nan: expected a number > 0"},
        {"--min-particles -3", "--min-particles -3: expected an integer >= 1"},
        {"--batch -1", "--batch -1: expected an integer in [0, 1048576]"},
        {"--lum-bins -1", "--lum-bins -1: expected an integer in [2, 256]"},
        {"--spp 0", "--spp 0: expected an integer in [1, 1048576]"},
        {"--density-scale 0", "--density-scale 0: expected a number in (0, 64]"},
        {"--spacing -1", "--spacing -1: expected a number in [0.0001, 2e+06]"},
        {"--spacing 1e300", "--spacing 1e+300: expected a number in [0.0001, 2e+06]"},
        {"--resolution 0x5", "--resolution '0x5': expected WxH"},
        {"--bake-resolution 5x0", "--bake-resolution '5x0': expected WxH"},
        {"--representative lloyd", "--representative 'lloyd': expected medoid or mean"}};
    for (const auto& [args, message] : bad) {
        // A folder that must stay absent: a refused option writes nothing.
        const pp::test::CliResult r =
            runCli("place " + scene + " " + args + " --no-cache -o /nonexistent/pp");
        INFO(args << ": " << r.output);
        CHECK(r.exitCode == 2);
        CHECK(r.output.find(message) != std::string::npos);
    }
}

TEST_CASE("a flag means the same in every subcommand", "[cli]") {
    // --batch 0 is automatic everywhere (evaluate used to refuse it); a negative one is refused
    // everywhere with the same words.
    for (const char* cmd : {"evaluate", "place"}) {
        const std::string probes =
            std::string(cmd) == "evaluate" ? " --probes /nonexistent/probes.json" : " --no-cache";
        const pp::test::CliResult r = runCli(std::string(cmd) + " " + scene + probes + " --batch -1");
        INFO(cmd << ": " << r.output);
        CHECK(r.exitCode == 2);
        CHECK(r.output.find("--batch -1: expected an integer in [0, 1048576]") != std::string::npos);
    }
    const pp::test::CliResult render =
        runCli("render " + scene + " --at 1,1,1 --bounces 65 -o /nonexistent/p.exr");
    CHECK(render.exitCode == 2);
    CHECK(render.output.find("--bounces 65: expected an integer in [0, 64]") != std::string::npos);
    // An output OpenImageIO would pick no EXR writer for is named before anything renders.
    const std::string notExr = (std::filesystem::temp_directory_path() / "pp_render_out.png").string();
    const pp::test::CliResult png = runCli("render " + scene + " --at 1,1,1 --spp 1 -o " + notExr);
    CHECK(png.exitCode == 2);
    CHECK(png.output.find("--output '" + notExr + "': expected a file name ending in .exr") !=
          std::string::npos);
    CHECK(!std::filesystem::exists(notExr));
    const pp::test::CliResult distance = runCli("distance a.exr b.exr --tau-fft -1");
    CHECK(distance.exitCode == 2);
    CHECK(distance.output.find("--tau-fft -1: expected a number > 0") != std::string::npos);
    // evaluate uses no OpenCL device, so it has no --device to ignore.
    CHECK(runCli("evaluate " + scene + " --probes x.json --device cpu").exitCode == 2);
}

TEST_CASE("the range checks accept their ends and refuse just past them", "[cli]") {
    using pp::cli::checkOption;
    CHECK_NOTHROW(checkOption("--spp", int64_t(1), pp::ranges::spp));
    CHECK_NOTHROW(checkOption("--spp", int64_t(1 << 20), pp::ranges::spp));
    CHECK_THROWS_AS(checkOption("--spp", int64_t((1 << 20) + 1), pp::ranges::spp), pp::InputError);
    CHECK_NOTHROW(checkOption("--fft-weight-base", 1.0, pp::ranges::fftWeightBase));
    CHECK_THROWS_AS(checkOption("--fft-weight-base", 0.0, pp::ranges::fftWeightBase), pp::InputError);
    CHECK_THROWS_AS(
        checkOption("--merge-radius", std::numeric_limits<double>::infinity(), pp::ranges::mergeRadius),
        pp::InputError);
    CHECK(pp::cli::parseResolution("0x0", "--bake-resolution", true) == glm::ivec2(0, 0));
    CHECK_THROWS_AS(pp::cli::parseResolution("0x0", "--resolution"), pp::InputError);
}

TEST_CASE("the scene file and the command line refuse a value in the same words", "[cli]") {
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("pp_options_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::pair<const char*, const char*> cases[] = {
        {R"("render": {"bounces": 65})", "expected an integer in [0, 64]"},
        {R"("render": {"spp": 0})", "expected an integer in [1, 1048576]"},
        {R"("placement": {"aggressiveness": -1})", "expected a number > 0"},
        {R"("placement": {"max_probes": 0})", "expected an integer >= 1"}};
    const char* flags[] = {"--bounces 65", "--spp 0", "--aggressiveness -1", "--max-probes 0"};
    for (size_t k = 0; k < std::size(cases); ++k) {
        const auto file = dir / ("scene" + std::to_string(k) + ".json");
        std::ofstream(file) << R"({"shapes": [{"type": "room", "min": [0, 0, 0], "max": [1, 1, 1]}], )"
                            << cases[k].first << "}";
        const pp::test::CliResult fromFile =
            runCli("place '" + file.string() + "' --no-cache -o /nonexistent/pp");
        const pp::test::CliResult fromFlag =
            runCli("place " + scene + " " + flags[k] + " --no-cache -o /nonexistent/pp");
        INFO(fromFile.output << "\n" << fromFlag.output);
        CHECK(fromFile.exitCode == 2);
        CHECK(fromFlag.exitCode == 2);
        CHECK(fromFile.output.find(cases[k].second) != std::string::npos);
        CHECK(fromFlag.output.find(cases[k].second) != std::string::npos);
    }
    std::filesystem::remove_all(dir);
}
