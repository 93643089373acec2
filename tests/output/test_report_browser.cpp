// report.html in a real browser (issue 12): headless Chromium opens a two_rooms report, runs its
// script, and what it saw is checked: no console errors, the tab script ran, one probe mark per
// probe and the walls in the lead picture, and a screenshot with wall-coloured pixels in it and,
// for each probe, far more pixels of its colour than its mark holds: its box's line.
// Skips with a warning where Chromium is not installed (scripts/setup installs Debian's).
#include <array>
#include <filesystem>
#include <regex>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "../cli/cli_run.hpp"
#include "core/image.hpp"
#include "output/probes_file.hpp"

namespace fs = std::filesystem;

namespace {

size_t occurrences(const std::string& s, const std::string& what) {
    size_t n = 0;
    for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + what.size()))
        ++n;
    return n;
}

} // namespace

TEST_CASE("report.html in headless Chromium: no errors, every probe and the walls on the plan",
          "[browser][cli]") {
    if (pp::test::runCommand("command -v chromium").exitCode != 0) {
        WARN("skipped: chromium is not installed (scripts/setup installs Debian's chromium)");
        return;
    }
    const fs::path dir = fs::temp_directory_path() / ("pp_browser_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const pp::test::CliResult run =
        pp::test::runCli("place '" PROBEPLACE_SOURCE_DIR
                         "/scenes/two_rooms.json' --no-cache --spp 4 --bake-resolution 0x0 -o '" +
                         dir.string() + "'");
    INFO(run.output);
    REQUIRE(run.exitCode == 0);
    const size_t probes = pp::readProbesFile(dir / "probes.json").probes.size();
    REQUIRE(probes >= 2);

    const std::string chromium =
        "timeout 120 chromium --headless --no-sandbox --disable-gpu --hide-scrollbars "
        "--user-data-dir='" +
        (dir / "profile").string() + "' --enable-logging=stderr --v=0 ";
    const std::string url = "'file://" + (dir / "report.html").string() + "'";
    const pp::test::CliResult dom =
        pp::test::runCommand(chromium + "--virtual-time-budget=3000 --dump-dom " + url);
    REQUIRE(dom.exitCode == 0);
    // Console messages come as "...:CONSOLE(line)] "message"": there must be none.
    CHECK(dom.output.find(":CONSOLE(") == std::string::npos);
    CHECK(dom.output.find("data-errors=\"") == std::string::npos);   // the attribute the page's script sets
    CHECK(dom.output.find("data-ready=\"1\"") != std::string::npos); // the page's script ran
    // The lead picture, as the browser parsed it: from its <svg> to the end of that element.
    const size_t from = dom.output.find("id=\"plan-all\"");
    REQUIRE(from != std::string::npos);
    const std::string plan = dom.output.substr(from, dom.output.find("</svg>", from) - from);
    CHECK(occurrences(plan, "class=\"probe-mark\"") == probes);
    CHECK(occurrences(plan, "class=\"geometry\"") >= 1);
    CHECK(occurrences(dom.output, "<section class=\"view\"") ==
          occurrences(dom.output, "<button type=\"button\""));
    // Each probe's colour, as its group on the plan gives it to its mark and its box.
    std::vector<std::array<float, 3>> colours;
    const std::regex group("<g class=\"probe[^\"]*\" style=\"--c:#([0-9a-f]{6})\"");
    for (auto it = std::sregex_iterator(plan.begin(), plan.end(), group); it != std::sregex_iterator();
         ++it) {
        const unsigned long c = std::stoul((*it)[1].str(), nullptr, 16);
        colours.push_back({float(c >> 16 & 255) / 255, float(c >> 8 & 255) / 255, float(c & 255) / 255});
    }
    CHECK(colours.size() == probes);

    const fs::path shot = dir / "shot.png";
    const pp::test::CliResult s =
        pp::test::runCommand(chromium + "--window-size=1200,900 --screenshot='" + shot.string() + "' " + url);
    INFO(s.output);
    REQUIRE(fs::exists(shot));
    const pp::PlanarImage img = pp::readImage(shot);
    CHECK(img.width == 1200);
    CHECK(img.height == 900);
    size_t wall = 0; // #3d3f45, the walls' fill: the walls are on screen
    for (size_t p = 0; p < size_t(img.width) * img.height; ++p)
        wall += std::abs(img.pixels[p] - 0x3d / 255.0f) < 0.01f &&
                std::abs(img.pixels[size_t(img.width) * img.height * 2 + p] - 0x45 / 255.0f) < 0.01f;
    CHECK(wall > 500);
    // A mark is a disc of radius 7 px (under 160 px of its colour); a box's line, 2 px wide around a
    // room, is hundreds more. Lines and marks of one colour at least 400 px: the box is drawn in it.
    const size_t plane = size_t(img.width) * img.height;
    for (const auto& c : colours) {
        size_t n = 0;
        for (size_t p = 0; p < plane; ++p)
            n += std::abs(img.pixels[p] - c[0]) < 0.02f && std::abs(img.pixels[plane + p] - c[1]) < 0.02f &&
                 std::abs(img.pixels[2 * plane + p] - c[2]) < 0.02f;
        INFO("colour " << c[0] << " " << c[1] << " " << c[2]);
        CHECK(n >= 400);
    }
    fs::remove_all(dir);
}
