// `probeplace evaluate` end to end through the binary: a placement's own
// error reproduced from its probes.json, a baseline at the same count, and
// bad input (a missing or malformed probes file, an unknown baseline) exiting 2
// with a message that names the file and the field.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "cli_run.hpp"
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

struct Cli {
    fs::path exe = PROBEPLACE_BINARY, dir;
    std::string out, err;
    int run(const std::string& args) {
        const std::string cmd = "\"" + exe.string() + "\" " + args + " > \"" + (dir / "out.txt").string() +
                                "\" 2> \"" + (dir / "err.txt").string() + "\"";
        const int rc = std::system(cmd.c_str());
        out = pp::test::readText(dir / "out.txt");
        err = pp::test::readText(dir / "err.txt");
        return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    }
};

} // namespace

TEST_CASE("probeplace evaluate reproduces the placement's error and runs a baseline at its count",
          "[evaluate][cli]") {
    Cli cli;
    if (!fs::exists(cli.exe)) {
        WARN("skipping: " << cli.exe << " is not built");
        return;
    }
    cli.dir = fs::temp_directory_path() / ("pp_evaluate_cli_" + std::to_string(::getpid()));
    fs::create_directories(cli.dir);
    const std::string scene =
        "\"" + (fs::path(PROBEPLACE_SOURCE_DIR) / "scenes" / "room_single_light.json").string() + "\"";
    const fs::path placed = cli.dir / "placed";
    REQUIRE(cli.run("place " + scene + " -o \"" + placed.string() +
                    "\" --bake-resolution 0x0 --spp 2 --no-adaptive") == 0);
    const nlohmann::json probesJson = nlohmann::json::parse(pp::test::readText(placed / "probes.json"));
    const size_t count = probesJson.at("probes").size();
    REQUIRE(count >= 1);
    const std::string probes = " --probes \"" + (placed / "probes.json").string() + "\"";

    INFO(cli.err);
    // Both on the full grid (--no-adaptive): the adaptive ones estimate the error on other points.
    REQUIRE(cli.run("evaluate " + scene + probes + " --json --spp 2 --no-adaptive") == 0);
    const nlohmann::json j = nlohmann::json::parse(cli.out);
    CHECK(j.at("probes").get<size_t>() == count);
    for (const char* k : {"mean", "p95", "max"})
        CHECK(j.at("error").at(k).is_number());
    CHECK(j.at("error").size() == 3);
    CHECK(j.at("seconds").get<double>() > 0);
    CHECK_FALSE(j.contains("baseline"));
    // Same render settings, probes on grid points: the very maps the placement evaluated.
    CHECK(j["error"]["mean"].get<double>() == Approx(probesJson["error"]["mean"].get<double>()).margin(1e-9));
    CHECK(j["error"]["max"].get<double>() == Approx(probesJson["error"]["max"].get<double>()).margin(1e-9));
    // The box lookup by default, in both commands; probes.json carries the fitted box (issue 10).
    CHECK(j.at("lookup") == "box");
    CHECK(probesJson.at("parameters").at("lookup") == "box");
    CHECK(probesJson.at("error").at("uncovered_fraction").get<double>() ==
          Approx(j.at("uncovered_fraction").get<double>()).margin(1e-12));
    for (const auto& p : probesJson.at("probes"))
        for (int a = 0; a < 3; ++a) {
            CHECK(p.at("projection").at("min")[a].get<double>() <= p.at("position")[a].get<double>());
            CHECK(p.at("projection").at("max")[a].get<double>() >= p.at("position")[a].get<double>());
        }
    REQUIRE(cli.run("evaluate " + scene + probes + " --json --spp 2 --lookup plain") == 0);
    const nlohmann::json plain = nlohmann::json::parse(cli.out);
    CHECK(plain.at("lookup") == "plain");
    CHECK(plain.at("uncovered_fraction").get<double>() == 0.0);
    CHECK(plain["error"]["mean"].get<double>() > j["error"]["mean"].get<double>());
    CHECK(cli.run("evaluate " + scene + probes + " --lookup cube") == 2);
    CHECK(cli.err.find("--lookup") != std::string::npos);
    CHECK(cli.run("place " + scene + " --merge-error lots -o \"" + (cli.dir / "never").string() + "\"") == 2);
    CHECK(cli.err.find("--merge-error") != std::string::npos);
    CHECK_FALSE(fs::exists(cli.dir / "never"));

    REQUIRE(cli.run("evaluate " + scene + probes + " --json --spp 2 --baseline greedy") == 0);
    const nlohmann::json g = nlohmann::json::parse(cli.out);
    CHECK(g.at("probes").get<size_t>() == count);
    CHECK(g.at("baseline") == "greedy");
    CHECK(g.at("error").at("mean").get<double>() >= 0);
    // e is at most 1 by construction; a baseline whose maps lost their norms broke that once.
    CHECK(g.at("error").at("max").get<double>() <= 1.0);
    CHECK(g.at("error").at("mean").get<double>() <= 1.0);

    // The readable table.
    REQUIRE(cli.run("evaluate " + scene + probes + " --spp 1 --resolution 16x8 --baseline uniform") == 0);
    CHECK(cli.out.find("baseline uniform") != std::string::npos);
    CHECK(cli.out.find("prefiltered") != std::string::npos);

    // Bad input: exit 2, naming the file and the field; nothing is rendered first.
    const fs::path missing = cli.dir / "no_such_probes.json";
    CHECK(cli.run("evaluate " + scene + " --probes \"" + missing.string() + "\"") == 2);
    CHECK(cli.err.find(missing.string()) != std::string::npos);
    CHECK(cli.run("evaluate " + scene + probes + " --baseline nope") == 2);
    CHECK(cli.err.find("--baseline") != std::string::npos);
    const fs::path bad = cli.dir / "bad.json";
    std::ofstream(bad) << "{\"probes\": [";
    CHECK(cli.run("evaluate " + scene + " --probes \"" + bad.string() + "\"") == 2);
    CHECK(cli.err.find(bad.string()) != std::string::npos);
    std::ofstream(bad, std::ios::trunc)
        << R"({"probes": [{"position": [1, 2, 3]}, {"position": [1, "x", 3]}]})";
    CHECK(cli.run("evaluate " + scene + " --probes \"" + bad.string() + "\"") == 2);
    CHECK(cli.err.find("probes[1].position") != std::string::npos);
    std::ofstream(bad, std::ios::trunc) << R"({"probes": [{"id": 0}]})";
    CHECK(cli.run("evaluate " + scene + " --probes \"" + bad.string() + "\"") == 2);
    CHECK(cli.err.find("probes[0].position") != std::string::npos);
    CHECK(cli.run("evaluate " + scene) == 2); // --probes is required

    std::error_code ec;
    fs::remove_all(cli.dir, ec);
}
